"""The former home of the dataclass flags, kept so that ``from deniednav.cli_flags import ...`` goes on working:
the code is :mod:`deniednav.cli.flags`."""

from deniednav.cli.flags import (
    add_dataclass_arguments,
    dataclass_from_args,
    field_docs,
    given_fields,
    parse_assignments,
    read_tables,
)

__all__ = [
    "add_dataclass_arguments",
    "dataclass_from_args",
    "field_docs",
    "given_fields",
    "parse_assignments",
    "read_tables",
]
