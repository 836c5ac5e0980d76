"""``python -m ftic.cli`` runs the ``ftic`` command line."""

import sys

from ftic.cli import main

sys.exit(main())
