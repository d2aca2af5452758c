"""``dexteleop-viz``: view a recorded dataset episode or an episode MCAP in Rerun.

Examples::

    dexteleop-viz --repo_id=local/balls --root=outputs/balls --episode=0 --save=ep0.rrd
    dexteleop-viz --mcap=outputs/balls/raw/episode_000000.mcap --save=ep0_raw.rrd
    dexteleop-viz --repo_id=local/balls --root=outputs/balls --mode=serve   # remote viewer

Headless it never waits for a display: ``--save`` writes an ``.rrd``; ``--mode=serve``
serves gRPC (the viewer connects to the printed URL) and keeps serving until Ctrl-C.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

from dexteleop.cli.cli_main import LightFlags, run_cli
from dexteleop.errors import ConfigError


@dataclass
class VizConfig:
    """``dexteleop-viz`` options.

    Attributes:
        repo_id: dataset id (with ``root``) to view.
        root: dataset folder.
        episode: episode index in the dataset.
        mcap: an episode MCAP file to view instead of a dataset.
        save: write an ``.rrd`` here.
        mode: ``none`` (file only), ``auto``, ``spawn``, ``serve`` or ``connect``.
        url: viewer URL for ``connect``.
        image_every: log every n-th camera frame (and fingertip deformation mosaic).
        f_min, f_max: force window [N] (default: from the dataset's ``meta/dexteleop.json``).
    """

    repo_id: str | None = None
    root: Path | None = None
    episode: int = 0
    mcap: Path | None = None
    save: Path | None = None
    mode: str = "none"
    url: str | None = None
    image_every: int = 1
    f_min: float | None = None
    f_max: float | None = None


LIGHT_FLAGS = LightFlags(VizConfig)
"""Checked before the dataset and Rerun modules are imported: every flag."""


def run(cfg: VizConfig) -> dict[str, object]:
    """View what ``cfg`` names; returns what was logged and where."""
    if (cfg.mcap is None) == (cfg.repo_id is None or cfg.root is None):
        raise ConfigError("give either --mcap=FILE or both --repo_id and --root")
    if cfg.save is None and cfg.mode == "none":
        raise ConfigError("nothing to show on: give --save=FILE.rrd or --mode=serve/spawn/connect")
    from dexteleop.datasets.dataset_schema import DatasetSchema
    from dexteleop.datasets.episode_viewer import (
        log_dataset_episode,
        log_mcap,
        recorded_force_window,
    )
    from dexteleop.datasets.rerun_view import RerunView, make_blueprint, open_recording

    cameras: list[str] = []
    tactile_images = False  # episode MCAPs hold no deformation maps
    if cfg.mcap is None:
        from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata

        assert cfg.repo_id is not None and cfg.root is not None
        meta = LeRobotDatasetMetadata(cfg.repo_id, root=cfg.root)
        schema = DatasetSchema.from_features(meta.features)
        cameras = list(schema.cameras)
        tactile_images = schema.tactile_images
    blueprint = make_blueprint(cameras, tactile_images)
    rec, url = open_recording(
        "dexteleop_viz", rrd_path=cfg.save, mode=cfg.mode, url=cfg.url, blueprint=blueprint
    )
    if url:
        print(f"serving Rerun at {url} (open with: rerun --connect {url})", flush=True)
    recorded = recorded_force_window(cfg.root if cfg.mcap is None else cfg.mcap.parent.parent)
    window = (
        cfg.f_min if cfg.f_min is not None else recorded[0],
        cfg.f_max if cfg.f_max is not None else recorded[1],
    )
    view = RerunView(rec, cameras, force_window=window, image_every=cfg.image_every)
    report = None
    if cfg.mcap is not None:
        n, report = log_mcap(view, cfg.mcap)
    else:
        assert cfg.repo_id is not None and cfg.root is not None
        n = log_dataset_episode(view, cfg.repo_id, cfg.root, cfg.episode)
    rec.flush()
    if url is None:
        rec.disconnect()  # closes the file sink, writing the .rrd footer
    return {
        "logged": n,
        "rrd": str(cfg.save) if cfg.save else None,
        "url": url,
        "mcap_report": report.to_dict() if report is not None else None,
    }


def _viz(cfg: VizConfig) -> dict[str, object]:
    out = run(cfg)
    if out["rrd"]:
        print(f"wrote {out['rrd']} ({out['logged']} entries; open with: rerun {out['rrd']})")
    if out["url"]:
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return out


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``dexteleop-viz``."""
    logging.basicConfig(level=logging.INFO)
    run_cli("dexteleop-viz", VizConfig, _viz, argv, light=LIGHT_FLAGS)


if __name__ == "__main__":
    main()
