"""The progress bar of analyze, export and render: on a terminal's stderr it counts to the total; --quiet, a
pipe or a log get nothing, so an error stays the one line on stderr."""
import io

from compacta.progress import Progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_terminal_sees_the_bar_and_its_time_left():
    out = Terminal()
    bar = Progress("export", "record", stream=out, mininterval=0)
    for done in range(1, 6):
        bar(done, 5)
    bar.close()
    text = out.getvalue()
    assert "export" in text and "4/5" in text and "5/5" in text and "record" in text
    assert "<00:00" in text             # tqdm's time left


def test_quiet_or_a_pipe_get_nothing():
    for stream, quiet in ((Terminal(), True), (io.StringIO(), False)):
        bar = Progress("analyze", "unit", quiet=quiet, stream=stream)
        bar(1, 2)
        bar(2, 2)
        bar.close()
        assert stream.getvalue() == ""
