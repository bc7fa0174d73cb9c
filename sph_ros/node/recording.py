"""The node's rerun recording: where it goes, opened without holding up a signal, closed
finalised (the logging itself is sph_ros.bridge.rerun_log)."""
from __future__ import annotations

from sph_ros.bridge.rerun_log import RerunLog, SinkUnavailable, check_sink, parse_sink
from sph_ros.node.parameters import StartupError
from sph_ros.node.preparation import run_watched

RECORDER_THREAD = "sph_recorder"


def choose_sink(sink: str, logger) -> str:
    """The rerun sink to open: a file that cannot be written is a start-up error (nothing
    would be recorded); a viewer that cannot open leaves the node running unrecorded."""
    try:
        check_sink(*parse_sink(sink))
    except SinkUnavailable as e:
        if parse_sink(sink)[0] == "save":
            raise StartupError(str(e)) from None
        logger.error(f"{e}; running without recording")
        return "off"
    return sink


def open_recorder(sink: str, rate: float, context) -> RerunLog:
    """Opening waits for a viewer (seconds when none answers), so a signal stops the wait."""
    def work():
        recorder = RerunLog(sink, rate)
        if not context.ok():   # abandoned by the signal: closed, not dropped
            recorder.close()
        return recorder
    return run_watched(work, RECORDER_THREAD, context)


def close_recorder(recorder: RerunLog | None, logger) -> None:
    """Flush and finalise; what could not be delivered is a warning."""
    if recorder is not None:
        problem = recorder.close()
        if problem:
            logger.warning(problem)
