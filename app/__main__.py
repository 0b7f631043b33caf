"""``python -m app`` is the ``aerotrace`` command."""

import sys

from app.cli import main

sys.exit(main())
