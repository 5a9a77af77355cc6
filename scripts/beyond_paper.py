#!/usr/bin/env python3
"""Beyond the paper: python scripts/beyond_paper.py noise|acceleration (stig_bringup.commands)"""

import sys

from stig_bringup.commands import beyond_paper

if __name__ == "__main__":
    sys.exit(beyond_paper())
