"""Every ROS process a test starts stays on loopback; each test module that
talks ROS picks its own domain id (see ros_context).

`pytest --busy-cores N` runs the suite with N busy-looping processes beside
it (`make test-loaded` keeps both cores of a 2-core machine busy), as on a
loaded or slower machine: nothing in the suite may depend on how fast the
machine is."""

import os
import subprocess
import sys

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


def pytest_addoption(parser):
    parser.addoption(
        "--busy-cores",
        type=int,
        default=0,
        metavar="N",
        help="keep N cores busy with spinning processes while the tests run",
    )


# A spinner dies with pytest, however pytest ends (prctl PR_SET_PDEATHSIG).
SPINNER = (
    "import ctypes, signal\nctypes.CDLL(None).prctl(1, signal.SIGKILL)\nwhile True:\n    pass\n"
)


@pytest.fixture(scope="session", autouse=True)
def busy_cores(request):
    spinners = [
        subprocess.Popen([sys.executable, "-c", SPINNER])
        for _ in range(request.config.getoption("--busy-cores"))
    ]
    try:
        yield len(spinners)
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()


@pytest.fixture
def ros_context(request):
    """A private, initialised rclpy Context on the module's ROS_DOMAIN."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=request.module.ROS_DOMAIN)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def reaped():
    """Starts a process with piped text output; whatever of it still runs at
    teardown is killed and reaped, also when the test failed."""
    started = []

    def start(cmd, env):
        proc = subprocess.Popen(
            cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        started.append(proc)
        return proc

    try:
        yield start
    finally:
        for proc in started:
            if proc.poll() is None:
                proc.kill()
            proc.communicate()
