"""``python -m aerotrace`` is the ``aerotrace`` command."""

import sys

from aerotrace.cli import main

sys.exit(main())
