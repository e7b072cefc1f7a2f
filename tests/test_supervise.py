"""When `up` starts its API's process again, and when it gives up (plumeforge/_supervise.py);
the real processes are tests/api/test_api_process.py's."""

from __future__ import annotations

from plumeforge._supervise import RestartPolicy, exit_status


def test_the_back_off_doubles_to_its_cap_and_the_fifth_failure_in_a_row_is_the_last() -> None:
    policy = RestartPolicy()
    assert [policy.failed(0.0) for _ in range(5)] == [0.5, 1.0, 2.0, 4.0, None]
    capped = RestartPolicy(first_s=1.0, cap_s=3.0, limit=10)
    assert [capped.failed(2.0) for _ in range(5)] == [1.0, 2.0, 3.0, 3.0, 3.0]


def test_a_process_that_served_long_enough_starts_the_count_again() -> None:
    policy = RestartPolicy()
    assert [policy.failed(5.0) for _ in range(3)] == [0.5, 1.0, 2.0]
    assert policy.failed(30.0) == 0.5 and policy.failures == 1  # it had served 30 s
    assert [policy.failed(0.0) for _ in range(4)] == [1.0, 2.0, 4.0, None]


def test_exit_status_names_the_signal() -> None:
    assert exit_status(-9) == "killed by SIGKILL"
    assert exit_status(-15) == "killed by SIGTERM"
    assert exit_status(0) == "exit code 0" and exit_status(3) == "exit code 3"
    assert exit_status(None) == "exit status unknown"
