"""Test-run isolation: one ROS_DOMAIN_ID per pytest run, localhost-only discovery.

Set at import time, before any test module imports rclpy or starts a node, so every process a
test starts inherits them. The domain is reserved with an exclusive lock file so that two test
runs on the same machine never share one.
"""
import fcntl
import os
import tempfile

_LOCK_DIR = os.path.join(tempfile.gettempdir(), "tailsitter-test-domains")
_lock_handle = None


def _reserve_domain_id() -> int:
    """Lock the first free domain in 120..219 for the life of this pytest process."""
    global _lock_handle
    os.makedirs(_LOCK_DIR, exist_ok=True)
    start = os.getpid() % 100
    for i in range(100):
        domain = 120 + (start + i) % 100
        handle = open(os.path.join(_LOCK_DIR, f"{domain}.lock"), "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _lock_handle = handle
        return domain
    raise RuntimeError(f"no free ROS_DOMAIN_ID in 120..219 (locks in {_LOCK_DIR})")


os.environ["ROS_DOMAIN_ID"] = str(_reserve_domain_id())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)
