"""``python -m cubispec.cli``: the ``cubispec`` command."""

import sys

from cubispec.cli.main import main

sys.exit(main())
