#!/usr/bin/env python3
"""A run's animation, from its recording alone: python scripts/replay.py RUN/recording
(stig_bringup.commands)"""

import sys

from stig_bringup.commands import replay

if __name__ == "__main__":
    sys.exit(replay())
