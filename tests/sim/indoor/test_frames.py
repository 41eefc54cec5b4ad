"""The renderer cache's OpenCV thread limit: one thread while a chunk renders, the caller's setting after."""

import cv2
import pytest

from sim.indoor.frames import cached_renderer, opencv_threads


class _Renderer:
    def __init__(self):
        self.threads, self.closed = None, False

    def plan(self, times):
        self.threads = cv2.getNumThreads()

    def close(self):
        self.closed = True


@pytest.fixture
def two_threads():
    before = cv2.getNumThreads()
    cv2.setNumThreads(2)
    yield
    cv2.setNumThreads(before)


def test_a_chunk_renders_with_one_opencv_thread_and_the_setting_is_restored(two_threads):
    with cached_renderer(_Renderer, (), ("k",), [(0, 0.0)], cache=False) as r:
        assert r.threads == 1 and cv2.getNumThreads() == 1
    assert r.closed and cv2.getNumThreads() == 2


def test_opencv_threads_restores_on_error(two_threads):
    with pytest.raises(RuntimeError):
        with opencv_threads(1):
            assert cv2.getNumThreads() == 1
            raise RuntimeError("boom")
    assert cv2.getNumThreads() == 2
