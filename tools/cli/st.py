"""``plc st show|check|survey|test``: Structured Text tools."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the command's parser to ``sub``, with :func:`run` as its handler."""
    st = sub.add_parser("st", help="Structured Text: show generated Python, check files")
    stsub = st.add_subparsers(dest="st_command", required=True, metavar="ACTION")
    sts = stsub.add_parser("show", help="print the Python generated from FILE.st[:POU]")
    sts.add_argument("target", metavar="FILE.st[:POU]")
    sts.add_argument("--with", dest="with_files", action="append", default=[],
                     metavar="FILE.st", help="other ST files the POU uses")
    stc = stsub.add_parser("check", help="compile ST files; exit 2 with FILE:LINE:COL errors")
    stc.add_argument("files", nargs="+", metavar="FILE.st")
    stv = stsub.add_parser("survey", help="share of an ST library's POUs that compile")
    stv.add_argument("root", metavar="DIR", help="folder of .st or TwinCAT .TcPOU files")
    stv.add_argument("--json", metavar="FILE", help="write the result as JSON")
    stt = stsub.add_parser("test", help="run TcUnit test suites on the virtual clock; "
                           "exit 1 when a test fails, 2 on a compile error")
    stt.add_argument("paths", nargs="+", metavar="PATH",
                     help="ST files or folders (a TwinCAT PLC project folder)")
    stt.add_argument("--library", dest="libraries", action="append", default=[],
                     metavar="DIR", help="a library folder (namespace: its .plcproj's "
                     "DefaultNamespace, else the folder's name); repeatable")
    stt.add_argument("--program", metavar="NAME",
                     help="the PROGRAM to cycle (default: the one calling TcUnit.RUN())")
    stt.add_argument("--junit", metavar="FILE", help="write a JUnit XML file for CI")
    stt.add_argument("--log", metavar="FILE", help="write TcUnit's log lines to FILE")
    stt.add_argument("--timeout-cycles", type=int, default=100_000, metavar="N",
                     help="stop, failed, after N cycles of 10 ms (default 100000)")
    st.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Carry out the command; the exit code."""
    from tools.commands.st import st_check, st_show

    if args.st_command == "survey":
        from tools.commands.st_survey import st_survey

        return st_survey(args)
    if args.st_command == "test":
        from tools.commands.st_test import st_test

        return st_test(args)
    return st_show(args) if args.st_command == "show" else st_check(args)
