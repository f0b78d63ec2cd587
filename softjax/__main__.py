"""``python -m softjax ...`` is the same as the ``softjax`` command (:func:`softjax.cli.main`)."""

import sys

from softjax.cli import main

sys.exit(main())
