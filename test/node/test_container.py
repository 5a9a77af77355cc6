"""Several executables' nodes in one process (runtime.process.spin_parts,
stig_bringup.spawner.container); the spawner's mission runs use it
(test_spawner's small mission: the world with the fire, the supervisor with
the first host, the same results as the in-process engine)."""

import pytest

from stig_bringup.spawner.container import main, parts_of
from stig_interfaces_py.runtime.process import Part, spin_parts


class CountingProcess:
    """A NodeProcess's spin loop without nodes: a spin period is a call;
    `error` is raised in the spin period `raise_at`."""

    def __init__(self, error=None, raise_at=0):
        self.spins = 0
        self._error, self._raise_at = error, raise_at

    def spin(self, until, between_spins) -> None:
        while not until():
            self.spins += 1
            if self.spins == self._raise_at:
                raise self._error
            between_spins()


def test_the_parts_spin_until_every_part_that_ends_is_done_and_report_together():
    polled = []
    world = Part(lambda _e: {"ticks": 3}, done=lambda: len(polled) >= 6, poll=lambda: None)
    host = Part(lambda error: {"failure": error}, poll=lambda: polled.append(1))
    process = CountingProcess()
    assert spin_parts(process, [world, host]) == {"ticks": 3, "failure": None}
    assert process.spins == 6  # the host would run on, the world ended the process


def test_a_part_s_error_ends_the_spin_and_reaches_only_that_part():
    class RuleBroke(Exception):
        pass

    seen = {}

    def finish(name):
        return lambda error: seen.update({name: error}) or {}

    parts = [
        Part(finish("supervisor"), done=lambda: False),
        Part(finish("host"), stops=(RuleBroke,)),
    ]
    spin_parts(CountingProcess(RuleBroke("drone 3"), raise_at=2), parts)
    assert seen["supervisor"] is None and str(seen["host"]) == "drone 3"
    with pytest.raises(ValueError):  # an error no part stops on is the process's
        spin_parts(CountingProcess(ValueError("bug"), raise_at=1), parts)


def test_a_container_without_known_parts_exits_2_naming_them(capsys):
    assert parts_of(["--config", "x.yaml", "--parts", "world,fire"]) == ["world", "fire"]
    assert parts_of(["--parts=supervisor,host", "--drones", "0-9"]) == ["supervisor", "host"]
    for argv in (["--config", "x.yaml"], ["--parts", "world,camera"], ["--parts"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [
            "stig_bringup.spawner.container: error: --parts takes a comma-separated list of "
            "world, fire, supervisor, host"
        ]
