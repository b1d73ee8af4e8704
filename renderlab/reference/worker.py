"""Worker entry point: ``python -m renderlab.reference.worker JOB.pkl OUT.npz``."""

import sys

from renderlab.reference.render import _child_main

if __name__ == "__main__":
    raise SystemExit(_child_main(sys.argv[1], sys.argv[2]))
