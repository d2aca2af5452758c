"""Shared constants of the policy tests (test modules do not import conftest)."""

CAMERAS = "{head: {width: 32, height: 24, fps: 30}}"
"""Recorded camera set: one tiny head camera."""
ENV_CAMERAS = "{head: {width: 32, height: 24}}"
"""The same cameras for ``--env.cameras``."""
REPO_ID = "local/policy_test"
