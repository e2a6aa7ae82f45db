"""Progress of a long step on stderr, the same for every stage: a bar redrawn in place on a
terminal; in a log file a line every `log_step` of the way (so a log does not fill with redraws;
log_step 0: a line at every call)."""

import sys


class ProgressBar:
    """`bar(fraction, text)`: the fraction done, in [0, 1], and what is happening now."""

    def __init__(self, label, width=40, stream=None, log_step=0.1):
        self.label, self.width, self.log_step, self.last = label, width, log_step, -1
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()

    def __call__(self, fraction, text="", log_text=None):
        """Draw the bar; `log_text` (default `text`) is what a log line says."""
        frac = min(max(fraction, 0.0), 1.0)
        if self.tty:
            n = int(frac * self.width)
            self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] "
                              f"{100 * frac:5.1f}%  {text}")
            if frac >= 1.0:
                self.stream.write("\n")
        else:
            tick = int(frac / self.log_step) if self.log_step > 0 else self.last + 1
            if tick > self.last:
                self.last = tick
                line = f"{self.label}: {100 * frac:5.1f}%  {text if log_text is None else log_text}"
                self.stream.write(line.rstrip() + "\n")
        self.stream.flush()

    def note(self, text):
        """One line of its own: what happens next, between bars."""
        self.stream.write(f"{self.label}: {text}\n")
        self.stream.flush()
