"""Phase files, process orchestration, MCAP recorder, replay, report and the in-process runner."""
