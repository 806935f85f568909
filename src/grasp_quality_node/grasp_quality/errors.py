"""The one error type of the core: bad input, named."""


class GraspInputError(ValueError):
    """Bad input: the message names the file, element, joint or field at fault."""
