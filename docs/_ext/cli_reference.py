"""The CLI reference, generated from the ``marl-switch`` parser itself so that it cannot drift from the flags.

The directive ``cli-reference`` walks ``marl_switch.cli.build_parser()``: one section per
subcommand, with its usage and every option, its help text (the config field's docstring for the
config flags) and its default. Nothing is parsed as markup: the help texts are shown as written.
"""

from __future__ import annotations

import argparse
from typing import Any

from docutils import nodes
from sphinx.util.docutils import SphinxDirective


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, one-line help, parser) of each subcommand, in the order ``--help`` lists them."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            return [(name, helps.get(name, ""), sub) for name, sub in action.choices.items()]
    return []


def _option_term(action: argparse.Action) -> str:
    names = ", ".join(action.option_strings) if action.option_strings else action.metavar or action.dest
    if action.nargs == 0:
        return str(names)
    metavar = action.metavar or (action.dest.upper() if action.option_strings else "")
    if isinstance(metavar, tuple):
        metavar = " ".join(metavar)
    return f"{names} {metavar}".strip()


def _option_help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    formatter = parser._get_formatter()
    text = formatter._expand_help(action) if action.help else ""
    return " ".join(text.split())


def _subcommand_section(name: str, summary: str, parser: argparse.ArgumentParser) -> nodes.section:
    title = f"marl-switch {name}"
    section = nodes.section(ids=[nodes.make_id(title)], names=[nodes.fully_normalize_name(title)])
    section += nodes.title(title, title)
    if summary:
        section += nodes.paragraph(summary, summary.capitalize() + ".")
    usage = " ".join(parser.format_usage().split())
    section += nodes.literal_block(usage, usage)
    options = nodes.definition_list()
    for action in parser._actions:
        if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
            continue
        term = _option_term(action)
        item = nodes.definition_list_item()
        item += nodes.term("", "", nodes.literal(term, term))
        definition = nodes.definition()
        text = _option_help(parser, action)
        if text:
            definition += nodes.paragraph(text, text)
        item += definition
        options += item
    section += options
    return section


class CliReference(SphinxDirective):
    """``cli-reference``: every ``marl-switch`` subcommand and option, read from the parser."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from marl_switch.cli import build_parser

        parser = build_parser()
        return [_subcommand_section(name, summary, sub) for name, summary, sub in _subcommands(parser)]


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("cli-reference", CliReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
