"""Errors raised for bad input files."""


class FormatError(ValueError):
    """A file is malformed: the message names the file and what is wrong with it."""

    def __init__(self, path, problem):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
