"""``python -m hullnav``: the command line, plus the paths a C++ project needs.

python -m hullnav --cmake-dir     the folder of hullnavConfig.cmake installed with the package
                                  (cmake -Dhullnav_DIR=$(python -m hullnav --cmake-dir) ...)
python -m hullnav --include-dir   the folder holding hullnav/core.hpp
"""

import sys

from .core.paths import cmake_dir, include_dir

if len(sys.argv) == 2 and sys.argv[1] in ("--cmake-dir", "--cmakedir", "--include-dir", "--includedir"):
    print(cmake_dir() if "cmake" in sys.argv[1] else include_dir())
    sys.exit(0)

from .cli import main  # noqa: E402

sys.exit(main())
