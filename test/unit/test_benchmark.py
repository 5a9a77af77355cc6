import pytest

from stig_bringup.performance.benchmark import graph_bound


def test_the_graph_can_run_no_faster_than_its_messaging_and_its_hosts_share_of_the_computation():
    # 10 ms of messaging a tick, and 5 ms of computation shared by 2 hosts: 12.5 ms.
    assert graph_bound(100.0, 1.0, 200.0, hosts=2, cpus=2) == pytest.approx(80.0)
    assert graph_bound(100.0, 1.0, 200.0, hosts=1, cpus=2) == pytest.approx(200.0 / 3.0)


def test_the_graph_can_run_no_faster_than_its_cpus_do_the_messaging_and_the_computation():
    # Hosts in parallel would allow 7.5 ms a tick; 25 ms of CPU on 2 CPUs take 12.5 ms.
    assert graph_bound(200.0, 20.0, 200.0, hosts=2, cpus=2) == pytest.approx(80.0)
