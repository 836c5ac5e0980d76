"""``python -m ftic.cli`` runs the ``ftic`` command line."""

import sys

from . import main

sys.exit(main())
