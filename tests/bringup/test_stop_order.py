"""Bringup stops the writers first and the recorder only once they are gone."""
import signal

from tailsitter_bringup import orchestrator
from tailsitter_sim import topics


class _FakeProcess:
    """Records each signal it receives (with the writers still alive then); exits on the first."""

    def __init__(self, name: str, log: list, others: dict) -> None:
        self.name, self.log, self.others, self.exited = name, log, others, False

    def alive(self) -> bool:
        return not self.exited

    def send(self, signum: int) -> None:
        writers_alive = [n for n, p in self.others.items() if n != self.name and p.alive()
                         and n != topics.RECORDER]
        self.log.append((self.name, signum, writers_alive))
        self.exited = True

    def wait(self, timeout_s: float) -> bool:
        return True

    def close(self) -> None:
        pass


def test_the_recorder_is_stopped_after_every_writer_has_exited():
    for graceful in (True, False):
        log, processes = [], {}
        for name in orchestrator.START_ORDER:
            processes[name] = _FakeProcess(name, log, processes)
        orchestrator._stop_graph(processes, graceful=graceful)
        assert [entry[0] for entry in log][-1] == topics.RECORDER
        assert sorted(entry[0] for entry in log[:-1]) == sorted(orchestrator.WRITERS)
        assert all(signum == signal.SIGINT for _, signum, _ in log)
        assert log[-1][2] == []  # no writer left when the recorder got its SIGINT
