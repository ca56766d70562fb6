"""``python -m rgbd_rbf`` is the ``rgbd-rbf`` command."""

from rgbd_rbf.cli import main

raise SystemExit(main())
