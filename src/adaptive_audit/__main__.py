"""``python -m adaptive_audit`` runs the command line."""

import sys

from adaptive_audit.cli import main

if __name__ == "__main__":
    sys.exit(main())
