"""``python -m dexteleop.evaluation`` = ``dexteleop-eval``."""

import sys

from dexteleop.evaluation.eval_cli import main

sys.exit(main())
