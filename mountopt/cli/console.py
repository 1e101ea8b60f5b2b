"""The command line's side of the terminal: signals, closed pipes and narrow encodings.

Standard library only, so that it costs nothing at start-up (the subcommands import the rest).

* **Signals** (SIGINT, SIGTERM, SIGHUP) end the command at once with one line (``interrupted``,
  for SIGINT) and status 128 + signal, without a traceback, whatever is running: an import
  (where numpy would turn a :class:`KeyboardInterrupt` into an ``ImportError``), an importlib
  callback (where Python would print it and carry on), a solver. Nothing is lost: results are
  only ever written atomically. While :mod:`mountopt.io.atomic` is writing
  (:func:`~mountopt.io.atomic.writing`), the signal raises :class:`KeyboardInterrupt` (SIGINT)
  or :class:`SystemExit` instead, so that the write's clean-up runs first: an interrupted run
  leaves no hidden staging folder and no temporary file.
* A stdout or stderr that cannot encode a character mountopt prints (θ, ·, ², ≤, …) gets it
  transliterated (``theta``, ``*``, ``^2``, ``<=``) instead of a ``UnicodeEncodeError``.
* A stdout closed by its reader (``mountopt analyze FILE | head -1``) ends the run quietly.
"""

from __future__ import annotations

import codecs
import os
import signal
import sys

__all__ = ["install_signal_handlers", "protect_streams", "silence_stdout",
           "TRANSLITERATIONS", "BROKEN_PIPE_STATUS", "INTERRUPTED_STATUS"]

INTERRUPTED_STATUS = 130
"""Exit status after SIGINT (128 + 2, the shell's convention)."""

BROKEN_PIPE_STATUS = 141
"""Exit status when stdout's reader has gone (128 + SIGPIPE, as a program killed by it)."""

TRANSLITERATIONS = {
    "θ": "theta", "Θ": "Theta", "φ": "phi", "Φ": "Phi", "ψ": "psi", "Ψ": "Psi", "η": "eta",
    "ω": "omega", "ρ": "rho", "κ": "kappa", "λ": "lambda", "Π": "Pi", "π": "pi", "Δ": "Delta",
    "δ": "delta", "σ": "sigma", "μ": "u", "ε": "eps", "·": "*", "×": "x", "²": "^2", "³": "^3",
    "⁻": "^-", "¹": "1", "≤": "<=", "≥": ">=", "≈": "~", "≠": "!=", "−": "-", "–": "-",
    "—": "-", "…": "...", "°": "deg", "‖": "||", "→": "->", "←": "<-", "±": "+/-", "√": "sqrt",
    "ᵀ": "^T", "∞": "inf", "“": '"', "”": '"', "‘": "'", "’": "'", "⁰": "^0",
}
"""Character → ASCII spelling, for a console that cannot encode the character."""

_HANDLER = "mountopt-transliterate"


def _transliterate(error: UnicodeEncodeError):
    text = error.object[error.start:error.end]
    return "".join(TRANSLITERATIONS.get(c, "?") for c in text), error.end


def protect_streams() -> None:
    """Make stdout and stderr transliterate what their encoding cannot hold."""
    try:
        codecs.lookup_error(_HANDLER)
    except LookupError:
        codecs.register_error(_HANDLER, _transliterate)
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is None or getattr(stream, "encoding", None) is None:
            continue  # not a text file of the terminal (e.g. a test's capture)
        try:
            "θ·²≤".encode(stream.encoding)
        except UnicodeEncodeError:
            reconfigure(errors=_HANDLER)
        except LookupError:
            pass


def _on_signal(signum, frame):  # noqa: ARG001 - the signal module's handler signature
    atomic = sys.modules.get("mountopt.io.atomic")  # never import from a signal handler
    if atomic is not None and atomic.writing():  # let the write remove what it staged first
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + signum)
    if signum == signal.SIGINT:
        _say(f"{_command}: interrupted\n")
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(128 + signum)


def _say(text: str) -> None:
    try:
        sys.stderr.write(text)
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


_command = "mountopt"


def install_signal_handlers(command: str = "mountopt") -> None:
    """End the process on SIGINT, SIGTERM and SIGHUP as described above.

    For the process that *is* the command (the console script, ``python -m mountopt``), not for
    a program that calls :func:`mountopt.cli.main` in-process: there the signals keep Python's
    defaults (a :class:`KeyboardInterrupt`, which ``main`` turns into one line and status 130).

    Parameters
    ----------
    command : str
        Name shown in the ``interrupted`` line, e.g. ``"mountopt solve"``.
    """
    global _command
    _command = command
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is None:
            continue
        try:
            signal.signal(number, _on_signal)
        except (ValueError, OSError):  # not the main thread, or not supported here
            pass


def silence_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's final flush cannot fail again
    on a pipe whose reader has gone (the recipe of the Python documentation, ``signal``)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
