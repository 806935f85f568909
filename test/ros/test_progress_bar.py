"""grasp_search's progress bar: drawn only when stdout is a terminal, one line rewritten in
place, ended with a newline before the summary."""

from __future__ import annotations

import io

import pytest

from grasp_quality_msgs.msg import SearchProgress
from grasp_quality_node.search_node import ProgressBar

pytestmark = pytest.mark.ros


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_bar_is_drawn_on_a_terminal_only():
    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        bar = ProgressBar(stream)
        for done in (0, 5, 10):
            bar(
                SearchProgress(total=10, done=done, collisions=2, force_closure=1, best_epsilon=0.2)
            )
        bar.end()
    assert pipe.getvalue() == ""
    text = tty.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n") and text.count("\n") == 1
    last = text.rstrip("\n").split("\r")[-1]
    assert last.startswith("[" + "#" * ProgressBar.WIDTH + "]") and "10/10 points" in last
    assert "best epsilon 0.2000" in last
