"""Input and output at the boundary: problem files (engineer's units) and atomic writes."""

from .atomic import write_bytes_atomic, write_text_atomic
from .problem_file import EXTENSION_SECTIONS, Problem, load_problem, parse_problem
from .toml_writer import dumps_problem, dumps_toml, problem_document
from .validate import FileReader

__all__ = [
    "EXTENSION_SECTIONS",
    "FileReader",
    "dumps_problem",
    "dumps_toml",
    "problem_document",
    "Problem",
    "load_problem",
    "parse_problem",
    "write_bytes_atomic",
    "write_text_atomic",
]
