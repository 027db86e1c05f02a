"""Files: streaming video frames, the initial-pose JSON and the result .npz (written atomically)."""

from __future__ import annotations

import json
import math
import os
import queue
import tempfile
import threading
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.errors import InitError, PintrackError, ResultError, VideoError
from pintrack.pose import Pose

if TYPE_CHECKING:
    from pintrack.tracker import FrameResult

# FFmpeg's own log lines ("File ended prematurely") would break the one-line error contract; our
# messages say what went wrong. Read when OpenCV first opens a video, so setting it here is in time.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")


class VideoReader:
    """Frames of a video file, decoded a few frames ahead on a thread of its own (memory does not grow with length).

    Decoding releases the GIL, so on two cores it overlaps the tracking of the frame before instead of
    adding to it; at most ``PREFETCH`` decoded frames wait in between.

    Attributes:
        path: the video file.
        width, height: frame size [px]; fps: frame rate [1/s]; frame_count: as the container says (may be 0).
        stopped_early: after iteration, True when decoding failed before the container's frame count.
    """

    def __init__(self, path: str | Path) -> None:
        """Open a video.

        Raises:
            VideoError: the file is missing, not a video, or has no frame.
        """
        self.path = Path(path)
        if not self.path.is_file():
            raise VideoError(f"video {str(self.path)!r} not found")
        if self.path.stat().st_size == 0:
            raise VideoError(f"video {str(self.path)!r} is empty")
        cap = _capture(self.path)
        ok, first = cap.read() if cap.isOpened() else (False, None)
        if not ok or first is None:
            cap.release()
            raise VideoError(f"{str(self.path)!r} is not a readable video (no frame could be decoded)")
        self._cap = cap
        self._first: NDArray[np.uint8] | None = np.asarray(first, dtype=np.uint8)
        self.height, self.width = first.shape[:2]
        self.fps = float(cap.get(cv2.CAP_PROP_FPS) or 30.0) or 30.0
        self.frame_count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.stopped_early = False
        self.decoded = 0

    PREFETCH = 4

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        """Yield (H, W, 3) uint8 BGR frames."""
        if self._first is None:
            raise VideoError(f"video {str(self.path)!r} can be read only once")
        first, self._first = self._first, None
        ahead: queue.Queue[NDArray[np.uint8] | None] = queue.Queue(self.PREFETCH)
        stop = threading.Event()

        def put(item: NDArray[np.uint8] | None) -> bool:
            while not stop.is_set():  # a consumer that stopped early must not leave this thread blocked
                try:
                    ahead.put(item, timeout=0.05)
                    return True
                except queue.Full:
                    pass
            return False

        def decode() -> None:
            try:
                while not stop.is_set():
                    ok, raw = self._cap.read()
                    if not ok or raw is None or not put(np.asarray(raw, dtype=np.uint8)):
                        break
            finally:
                put(None)

        worker = threading.Thread(target=decode, name="pintrack-decode", daemon=True)
        worker.start()
        try:
            frame: NDArray[np.uint8] | None = first
            while frame is not None:
                self.decoded += 1
                yield frame
                frame = ahead.get()
            self.stopped_early = 0 < self.frame_count and self.decoded < self.frame_count - 1
        finally:
            stop.set()
            worker.join()
            self._cap.release()


def _capture(path: Path) -> cv2.VideoCapture:
    """``path`` opened for decoding on one thread where the backend allows it, else as OpenCV chooses.

    Why one: the decoding already runs beside the tracking on a thread of its own, and the decoder's own
    threads only contend with the tracker's for two cores. Decoding alone, FFV1 took 3.5 / 9.0 ms of CPU a
    frame at 320x240 / 640x480 on one thread against 4.5 / 12.5 on two (BENCHMARKS.md, "The scene on a
    second thread"); the frames are the same.
    """
    threads = getattr(cv2, "CAP_PROP_N_THREADS", None)
    if threads is not None:
        cap = cv2.VideoCapture(str(path), cv2.CAP_ANY, [threads, 1])
        if cap.isOpened():
            return cap
        cap.release()
    return cv2.VideoCapture(str(path))


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InitError(f"{what} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise InitError(f"{what} is {value!r}; it must be finite")
    return out


def read_json(path: str | Path, what: str, error: type[PintrackError], missing_hint: str = "") -> Any:
    """The JSON document in a file, or one clear error naming ``what`` it is and what went wrong.

    Args:
        path: the file.
        what: how to name it in the message (e.g. "init file").
        error: the exception class to raise.
        missing_hint: appended to the not-found message.

    Raises:
        error: the file is missing or is not valid JSON.
    """
    p = Path(path)
    if not p.is_file():
        raise error(f"{what} {str(p)!r} not found{missing_hint}")
    try:
        return json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{what} {str(p)!r} is not valid JSON: {exc}") from None


def read_init(path: str | Path, body: Body) -> Pose:
    """Read an initial pose ``{"q": [nq numbers], "scale": s}``.

    Raises:
        InitError: missing file, bad JSON, wrong length, non-finite values or a non-positive scale.
    """
    p = Path(path)
    doc = read_json(p, "init file", InitError)
    if not isinstance(doc, dict) or "q" not in doc or "scale" not in doc:
        raise InitError(f"init file {str(p)!r} must be an object with 'q' and 'scale'")
    if not isinstance(doc["q"], list):
        raise InitError(f"init file {str(p)!r}: 'q' must be a list of {body.nq} numbers")
    q = np.array([_number(v, f"q[{i}]") for i, v in enumerate(doc["q"])])
    if q.shape != (body.nq,):
        raise InitError(f"init file {str(p)!r}: 'q' has {q.size} values, the body needs {body.nq}")
    scale = _number(doc["scale"], "scale")
    if scale <= 0:
        raise InitError(f"init file {str(p)!r}: scale {scale} must be positive [px/m]")
    if not np.any(q[3:7]):
        raise InitError(f"init file {str(p)!r}: quaternion q[3:7] is zero")
    return Pose(q=body.clip(q), scale_px_per_m=scale)


def write_init(path: str | Path, pose: Pose, **extra: Any) -> None:
    """Write an initial pose (atomically), with optional extra fields."""
    doc = {"q": [float(v) for v in pose.q], "scale": float(pose.scale_px_per_m), **extra}
    _atomic_write(Path(path), json.dumps(doc, indent=1).encode())


def check_writable(path: str | Path) -> None:
    """Fail early (before hours of tracking) when ``path``'s folder cannot take a new file.

    Raises:
        ResultError: the folder is missing or not writable, or the path is a folder.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ResultError(f"output {str(p)!r} is a folder")
    if not folder.is_dir():
        raise ResultError(f"output folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise ResultError(f"output folder {str(folder)!r} is not writable")


def _atomic_write(path: Path, payload: bytes) -> None:
    check_writable(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent if str(path.parent) else ".")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class ResultLog:
    """A run's per-frame results packed into arrays as they come, for :func:`write_result`.

    Kept as a list of :class:`pintrack.tracker.FrameResult`, a frame took about 3 kB of Python objects; here
    it takes its numbers alone, ``nq + P + 6`` float64 (0.4 kB on the default body), in arrays grown by
    doubling, so a long video's results stay small beside the tracker's own memory.
    """

    def __init__(self) -> None:
        """An empty log."""
        self._n = 0
        self._q = np.empty((0, 0))  # (capacity, nq)
        self._stats = np.empty((0, 6))  # (capacity, 6): scale, residual, inliers, pixels, confidence, lost
        self._parts = np.empty((0, 0))  # (capacity, P), nan where a frame has none

    def __len__(self) -> int:
        """The number of frames logged."""
        return self._n

    def append(self, result: FrameResult) -> None:
        """Log the next frame's result.

        Raises:
            ResultError: its q or part confidences are not as long as the frames' before.
        """
        q, parts = np.asarray(result.q, dtype=np.float64), np.asarray(result.part_confidence, dtype=np.float64)
        if self._n == 0:
            self._q, self._stats, self._parts = np.empty((64, q.size)), np.empty((64, 6)), np.empty((64, 0))
        elif q.size != self._q.shape[1]:
            raise ResultError(f"frame {self._n} has {q.size} values of q, the frames before {self._q.shape[1]}")
        if parts.size and parts.size != self._parts.shape[1]:
            if self._parts.shape[1]:
                raise ResultError(f"frame {self._n} has {parts.size} part confidences, the frames before "
                                 f"{self._parts.shape[1]}")
            self._parts = np.full((len(self._q), parts.size), np.nan)  # the frames before had none
        if self._n == len(self._q):
            self._q, self._stats, self._parts = (np.concatenate([a, np.empty_like(a)])
                                                 for a in (self._q, self._stats, self._parts))
        i = self._n
        self._q[i] = q
        self._stats[i] = (result.scale_px_per_m, result.residual, result.inlier_fraction, result.n_pixels,
                          result.confidence, result.lost)
        self._parts[i] = parts if parts.size else np.nan
        self._n += 1

    def arrays(self, fps: float = 30.0, partial: bool = False) -> dict[str, NDArray[Any]]:
        """The per-frame arrays of the run, as ``pintrack track`` writes them (see :func:`write_result`).

        Args:
            fps: the video's frame rate, for ``time_s``.
            partial: the run stopped before the video's end (Ctrl-C or a failure).

        Returns:
            ``q`` (T, nq) and ``scale`` (T,) [px/m] as CONVENTIONS.md fixes them; ``residual`` (T,) [grey],
            ``inlier_fraction``, ``n_pixels``, ``confidence`` and ``lost`` (T,); ``part_confidence`` (T, P),
            nan where a frame has none (frame 0); ``time_s`` (T,) [s]; ``partial`` () bool.
        """
        n = self._n
        stats = self._stats[:n]
        return {
            "q": self._q[:n].copy(),
            "scale": stats[:, 0].copy(),
            "residual": stats[:, 1].copy(),
            "inlier_fraction": stats[:, 2].copy(),
            "n_pixels": stats[:, 3].astype(np.int64),
            "confidence": stats[:, 4].copy(),
            "lost": stats[:, 5] != 0.0,
            "part_confidence": self._parts[:n].copy(),
            "time_s": np.arange(n) / fps,
            "partial": np.array(partial),
        }


def result_arrays(results: Iterable[FrameResult], fps: float = 30.0, partial: bool = False) -> dict[str, NDArray[Any]]:
    """The per-frame arrays of a run, as ``pintrack track`` writes them (see :func:`write_result`).

    Args:
        results: the tracker's results, frame 0 first.
        fps: the video's frame rate, for ``time_s``.
        partial: the run stopped before the video's end (Ctrl-C or a failure).

    Returns:
        as :meth:`ResultLog.arrays`.
    """
    log = ResultLog()
    for result in results:
        log.append(result)
    return log.arrays(fps, partial)


def write_result(path: str | Path, body: Body, arrays: dict[str, NDArray[Any]]) -> None:
    """Write a result .npz atomically (a temporary file renamed): an earlier result is never clobbered.

    Args:
        path: the .npz to write.
        body: the tracked body (gives ``joint_names``).
        arrays: at least ``q`` (T, nq) and ``scale`` (T,); more per-frame arrays may follow.
    """
    p = Path(path)
    check_writable(p)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".npz", dir=p.parent if str(p.parent) else ".")
    os.close(fd)
    try:
        np.savez(tmp, joint_names=np.array(body.joint_names, dtype=str), **arrays)  # type: ignore[arg-type]
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_result(path: str | Path) -> dict[str, NDArray[Any]]:
    """Read a result .npz into a dict of arrays.

    Raises:
        ResultError: missing file, not an npz, or without ``q``/``scale``.
    """
    p = Path(path)
    if not p.is_file():
        raise ResultError(f"result {str(p)!r} not found")
    # np.load takes any other file for a pickle or a lone .npy array, and says so in terms of those
    if not zipfile.is_zipfile(p):
        raise ResultError(f"result {str(p)!r} is not a .npz archive (as `pintrack track` writes)")
    try:
        with np.load(p, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
    except Exception as exc:
        raise ResultError(f"result {str(p)!r} is not a readable .npz: {exc}") from None
    for key in ("q", "scale"):
        if key not in out:
            raise ResultError(f"result {str(p)!r} has no {key!r} array")
    return out
