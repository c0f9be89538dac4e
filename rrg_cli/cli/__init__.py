"""The ``rrg`` command line. Every command is a thin ``cmd_*.py`` module over the library."""

import os

# The hot paths are many small matrix products: on a two-core machine BLAS threads cost more
# than they give (HSVI's backups run at half the rate with them). A user's setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
