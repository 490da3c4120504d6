"""Example: a fixed-gain PID cruise controller brought to the SIL as the awpid node's
replacement (``node``) and as an in-process command source (``controller``); README.md."""
