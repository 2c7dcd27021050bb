"""Command-line usage errors as one line, and flags shown as flags in ``--help`` (typer/click, formatted our way)."""

from __future__ import annotations

import sys

import typer


def click_exceptions():
    """The module of typer's click exception classes, whichever click typer runs on (its own copy or click).

    Found through the public ``typer.BadParameter``, so that no private module is named here.
    """
    return sys.modules[typer.BadParameter.__module__]


def option_value(opts: list[str], argv: list[str]) -> str | None:
    """The value typed after one of ``opts`` (``--draws many`` or ``--draws=many``), if any.

    Parameters
    ----------
    opts : list of str
        The option's names (``["--draws"]``).
    argv : list of str
        The arguments as typed.
    """
    for i, token in enumerate(argv):
        for opt in opts:
            if token == opt and i + 1 < len(argv):
                return argv[i + 1]
            if token.startswith(opt + "="):
                return token[len(opt) + 1 :]
    return None


def usage_error_line(exc, argv: list[str]) -> str:
    """One line for a command-line usage error: the option or argument, what is wrong, and the value typed.

    Parameters
    ----------
    exc : click.UsageError
        The parser's error (typer/click would print it as a multi-line panel).
    argv : list of str
        The arguments as typed (after the program name).
    """
    exceptions = click_exceptions()
    param = getattr(exc, "param", None)
    command = exc.ctx.command_path if exc.ctx is not None else "auvtrack"
    name = None if param is None else param.opts[0] if param.param_type_name == "option" else param.name.upper()
    if isinstance(exc, exceptions.MissingParameter) and param is not None:
        return f"{name}: missing (required; see '{command} --help')"
    if isinstance(exc, exceptions.BadParameter) and param is not None:
        reason = " ".join(str(exc.message).split()).rstrip(".")
        value = option_value(list(param.opts) + list(param.secondary_opts), argv)
        return f"{name}: {reason}" + (f" (got {value!r})" if value is not None else "")
    return " ".join(exc.format_message().split()) + f" (see '{command} --help')"


def flags_shown_as_flags(group) -> None:
    """Drop the ``<bool>`` type that typer's help prints after every flag (``--float32 <bool>``, ``--help <bool>``).

    A flag takes no value, so its help line must not show one: typer renders a parameter's metavar, and an empty
    metavar renders nothing.
    """
    for command in [group, *getattr(group, "commands", {}).values()]:
        for param in command.params:
            if getattr(param, "is_flag", False) or getattr(param, "count", False):
                param.metavar = ""
        make_help = command.get_help_option

        def help_option(ctx, make_help=make_help):
            option = make_help(ctx)
            if option is not None:
                option.metavar = ""
            return option

        command.get_help_option = help_option
