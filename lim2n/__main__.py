"""``python -m lim2n`` runs the command line."""

from lim2n.cli import main

raise SystemExit(main())
