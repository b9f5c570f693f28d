"""A contained child's output, shown as its own: each line of what a child writes to its
standard error is prefixed with the child's label and its control characters are written
out, so a plug-in's output can neither pass for the harness's lines nor erase them."""

from __future__ import annotations

import os
import sys
import threading

MAX_LINE = 2000  # characters of one line of a child's output shown (the rest is cut)


def _escaped(text: str) -> str:
    """`text` with every control character (ANSI escapes, carriage returns) written out."""
    return "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in text)


def relay_output(fd: int, label: str) -> threading.Thread:
    """Copy what a contained child writes to its standard error (the read end `fd` of its
    pipe, owned and closed here) onto ours, line by line, each line prefixed with `label`
    and its control characters escaped: a plug-in's output cannot pass for the harness's,
    erase lines or move the cursor."""

    def show(line: bytes) -> None:
        text = _escaped(line.decode("utf-8", "replace").rstrip("\r"))
        if len(text) > MAX_LINE:
            text = text[:MAX_LINE] + " [cut]"
        try:
            sys.stderr.write(f"{label}: {text}\n")
            sys.stderr.flush()
        except (OSError, ValueError):
            pass

    def pump() -> None:
        pending = b""
        try:
            while True:
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    break
                *lines, pending = (pending + chunk).split(b"\n")
                for line in lines:
                    show(line)
                if len(pending) > 4 * MAX_LINE:
                    show(pending)
                    pending = b""
        except OSError:
            pass
        finally:
            if pending:
                show(pending)
            os.close(fd)

    thread = threading.Thread(target=pump, name=f"output of {label}", daemon=True)
    thread.start()
    return thread
