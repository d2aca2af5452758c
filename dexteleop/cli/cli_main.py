"""The one way every ``dexteleop-*`` command parses its flags and reports errors.

Each command is a draccus dataclass config (LeRobot's convention: ``--key=value``,
``--group.key=value``, ``--config_path=FILE``, ``--help``) and a function of it.
:func:`run_cli` parses, runs, and turns a :class:`DexTeleopError` into one line on stderr
and exit status 2, so a typo never ends in a traceback. Commands whose config holds
LeRobot's own registries (``--robot.type``, ``--teleop.type``, ``--policy.type``,
``--env.type``) are parsed by LeRobot's parser, which also loads plugins
(``--*.discover_packages_path``) and pretrained configs (``--policy.path``).

Importing LeRobot and torch takes seconds, so a command first checks what it can without
them (:class:`LightFlags`: its plain options, in LeRobot-free dataclasses that its full
config derives from) and answers a bad flag there, at once, in the same one line.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import importlib
import importlib.util
import io
import logging
import re
import sys
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from dexteleop.errors import ConfigError, DexTeleopError

# Flags that end parsing before any config exists (help) or load a config from a file.
_NO_PRECHECK = ("--config_path", "--help", "-h")


def flag_error_line(exc: BaseException, argv: Sequence[str] | None = None) -> str | None:
    """One line naming the flag, the value and what is allowed, from a draccus parse
    error (its cause chain holds our :class:`ConfigError` or draccus' own reason)."""
    from draccus.utils import DecodingError

    path: list[str] = []
    leaf: BaseException | None = None
    e: BaseException | None = exc
    for _ in range(50):
        if e is None:
            break
        if isinstance(e, DecodingError):
            if len(e.key_path) >= len(path):  # inner errors carry the full path
                path = [str(k) for k in e.key_path]
            leaf = e
        if isinstance(e, ConfigError):
            leaf = e
            break
        e = e.__cause__
    if leaf is None:
        return None
    raw = leaf.message if isinstance(leaf, DecodingError) else str(leaf)
    msg = raw.strip().splitlines()[-1].strip() if raw.strip() else type(leaf).__name__
    msg = re.sub(r"^`[^`]*`: ", "", msg)
    head = re.match(r"^[A-Za-z_]\w*", msg)
    if head and msg[head.end() :][:1] in (" ", "="):
        # The message starts with the field's name: name the full flag the user typed.
        for arg in argv or []:
            flag = arg[2:].split("=", 1)[0] if arg.startswith("--") else ""
            if flag.split(".")[-1] == head.group(0) and flag != head.group(0):
                return f"--{flag}{msg[head.end() :]}"
    prefix = ".".join(path)
    if not prefix or msg.startswith(prefix.split(".")[0] + "."):
        return msg
    return f"--{prefix}: {msg}"


def check_flags(prog: str, config_class: type, argv: Sequence[str]) -> None:
    """Parse once up front so that a bad flag ends in one line (exit 2), not a traceback.

    LeRobot's ``--<field>.path`` flags and plugin-discovery flags are left to LeRobot's
    parser (they are not config fields).
    """
    import draccus

    args = [a for a in argv if not re.match(r"^--[\w.]*discover_packages_path(=|$)", a)]
    plugins = len(args) < len(argv)
    get_path_fields = getattr(config_class, "__get_path_fields__", None)
    if callable(get_path_fields):
        from lerobot.configs.parser import filter_path_args

        args = filter_path_args(get_path_fields(), args)
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            draccus.parse(config_class, args=args)
    except SystemExit:
        if not plugins:  # else a plugin not loaded yet may define a type; LeRobot's parse says
            _one_line_exit(prog, _argparse_message(err.getvalue()))
    except Exception as e:
        line = flag_error_line(e, list(argv))
        if line is not None:
            _one_line_exit(prog, line)


def _argparse_message(stderr: str) -> str:
    """argparse's own message (after its usage lines), an unknown flag named as
    :func:`check_light_flags` names it."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    message = re.sub(r"^.*?error: ", "", lines[-1]) if lines else "bad flags"
    unknown = re.match(r"unrecognized arguments: --([^\s=]+)", message)
    if unknown:
        return f"unknown flag --{unknown.group(1)}; see --help"
    return message


def _one_line_exit(prog: str, message: str) -> typing.NoReturn:
    print(f"{prog}: {message}", file=sys.stderr)
    raise SystemExit(2) from None


@dataclass(frozen=True)
class Choice:
    """The options of one type of a LeRobot registry field that the light check knows
    (``--teleop.type=dexteleop_quest``).

    Attributes:
        options: LeRobot-free dataclass of the type's own fields and checks; the registered
            config class derives from it.
        left_out: fields the registered class adds (LeRobot's ``id``, ...): their flags are
            left to the full parse.
    """

    options: type
    left_out: tuple[str, ...] = ()


@dataclass(frozen=True)
class LightFlags:
    """What a command checks before it imports LeRobot and torch (:func:`check_light_flags`).

    Attributes:
        config: LeRobot-free dataclass of the command's plain options; the full config
            derives from it, so its checks (``__post_init__``) are the full config's.
        choices: the full config's LeRobot registry fields (``robot``, ``teleop``): the
            types known here by their ``--<field>.type`` (key ``None``: the type used when
            the flag is not given). Flags of any other type are left to the full parse.
        left_out: further fields of the full config (``env``, ``policy``), left to the full
            parse; ``None``: every flag ``config`` lacks (the full config is LeRobot's own).
    """

    config: type
    choices: Mapping[str, Mapping[str | None, Choice]] = field(default_factory=dict)
    left_out: tuple[str, ...] | None = ()


def _flags(args: Sequence[str]) -> list[tuple[str | None, list[str]]]:
    """``[(key, tokens)]``: ``--a.b=v`` is ``("a.b", [...])``, ``--a.b v`` takes ``v`` along;
    other tokens have key None."""
    out: list[tuple[str | None, list[str]]] = []
    i = 0
    while i < len(args):
        arg = args[i]
        if arg.startswith("--") and len(arg) > 2:
            key = arg[2:].split("=", 1)[0]
            tokens = [arg]
            if "=" not in arg and i + 1 < len(args) and not args[i + 1].startswith("--"):
                i += 1
                tokens.append(args[i])
            out.append((key, tokens))
        else:
            out.append((None, [arg]))
        i += 1
    return out


def _dataclass_of(hint: Any) -> type | None:
    """The dataclass a field's type holds (``X``, ``X | None``), if any."""
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            found = _dataclass_of(arg)
            if found is not None:
                return found
    return None


def _unknown_part(cls: type, key: str) -> tuple[str, str, list[str]] | None:
    """None when ``key`` (``a.b.c``) names a field path of dataclass ``cls``; else the path
    before the first part that does not, that part, and the names allowed there."""
    current: type | None = cls
    parts = key.split(".")
    for i, part in enumerate(parts):
        names = [] if current is None else [f.name for f in dataclasses.fields(current) if f.init]
        if part not in names:
            return ".".join(parts[:i]), part, names
        assert current is not None
        current = _dataclass_of(typing.get_type_hints(current)[part])
    return None


def check_light_flags(prog: str, light: LightFlags, argv: Sequence[str]) -> None:
    """Check the flags ``light`` covers, before the command imports LeRobot and torch.

    A bad value or an unknown flag ends in one line on stderr and exit status 2, as
    :func:`check_flags`; flags ``light`` does not cover (LeRobot's, a robot type of a
    plugin) are left to the full parse, and so are errors other than a
    :class:`ConfigError` or a parse error.
    """
    import draccus

    if any(a.startswith(_NO_PRECHECK) for a in argv):
        return
    flags = _flags(argv)
    # Each registry field checked here: its type is given (or defaulted) and known, and
    # neither a plugin, a pretrained path nor a whole-field value may change it.
    selected: dict[str, Choice] = {}
    for name, known in light.choices.items():
        keys = [k for k, _ in flags if k is not None and (k == name or k.startswith(name + "."))]
        if any(k in (name, f"{name}.path", f"{name}.discover_packages_path") for k in keys):
            continue
        given = [t for k, t in flags if k == f"{name}.type"]
        type_name = None
        if given:
            last = given[-1]
            type_name = last[0].split("=", 1)[1] if "=" in last[0] else last[-1]
        elif keys:
            # A registry field's flags need its type (LeRobot's registries have no default).
            example = next((t for t in known if t is not None), "...")
            _one_line_exit(prog, f"--{keys[0]} needs --{name}.type (e.g. --{name}.type={example})")
        choice = known.get(type_name)
        if choice is not None:
            selected[name] = choice
    cls = light.config
    if selected:
        cls = dataclasses.make_dataclass(
            cls.__name__,
            [(n, c.options, field(default_factory=c.options)) for n, c in selected.items()],
            bases=(cls,),
        )
    kept: list[str] = []
    for key, tokens in flags:
        if key is None:
            kept += tokens  # a stray value: the parse below names it
            continue
        if key.endswith("discover_packages_path"):
            continue  # LeRobot's plugin flags
        head, _, rest = key.partition(".")
        if head in light.choices:
            choice = selected.get(head)
            if choice is None or rest == "type" or rest.split(".")[0] in choice.left_out:
                continue  # a type not known here, or a field its registered class adds
        elif light.left_out is None:
            if _unknown_part(cls, key) is None:
                kept += tokens
            continue  # LeRobot's own config knows the flags that are not ours
        elif head in light.left_out:
            continue
        unknown = _unknown_part(cls, key)
        if unknown is not None:
            prefix, part, allowed = unknown
            near = difflib.get_close_matches(part, allowed, n=1)
            where = f"{prefix}." if prefix else ""
            hint = f"did you mean --{where}{near[0]}?" if near else "see --help"
            _one_line_exit(prog, f"unknown flag --{key}; {hint}")
        kept += tokens
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            draccus.parse(cls, args=kept)
    except SystemExit:
        _one_line_exit(prog, _argparse_message(err.getvalue()))  # a missing value, a stray token
    except Exception as e:
        line = flag_error_line(e, list(argv))
        if line is not None:
            _one_line_exit(prog, line)


def run_cli[C](
    prog: str,
    config_class: type[C] | str,
    fn: Callable[[C], Any],
    argv: Sequence[str] | None = None,
    *,
    lerobot_parser: bool = False,
    light: LightFlags | None = None,
    prepare: Callable[[list[str]], list[str]] | None = None,
) -> Any:
    """Parse ``argv`` (default: the command line) into ``config_class`` and run ``fn(cfg)``.

    Args:
        prog: the command's name, printed before an error.
        config_class: the command's draccus dataclass config, or ``"module:Class"`` to
            import it after the light check.
        fn: the command; its return value is returned.
        argv: flags without the program name.
        lerobot_parser: parse with LeRobot's ``parser.wrap`` (configs that hold LeRobot's
            robot, teleoperator, policy or env registries), after loading the installed
            LeRobot plugins.
        light: what to check first, before any heavy import (:func:`check_light_flags`).
        prepare: turns the flags into those parsed (defaults put before them), after the
            light check; may raise :class:`DexTeleopError`.

    Raises:
        SystemExit: 2 on a bad flag or any :class:`DexTeleopError` (one line on stderr),
            130 on Ctrl-C.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if light is not None:
            check_light_flags(prog, light, args)
        if prepare is not None:
            args = list(prepare(args))
        if isinstance(config_class, str):
            module, _, name = config_class.partition(":")
            config_class = getattr(importlib.import_module(module), name)
        assert isinstance(config_class, type)
        if lerobot_parser:
            from lerobot.utils.import_utils import register_third_party_plugins

            register_third_party_plugins()
        if not any(a.startswith(_NO_PRECHECK) for a in args):
            check_flags(prog, config_class, args)
        if lerobot_parser:
            return _run_lerobot_parser(prog, config_class, fn, args)
        import draccus

        return fn(draccus.parse(config_class, args=args))
    except DexTeleopError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        raise SystemExit(130) from None


def _run_lerobot_parser(prog: str, config_class: type, fn: Callable, args: list[str]) -> Any:
    from lerobot.configs import parser

    def command(cfg: Any) -> Any:
        return fn(cfg)

    # parser.wrap reads the config class from the first argument's annotation and the
    # flags from sys.argv (LeRobot's configs also read sys.argv when they validate, e.g.
    # for --policy.path), so the flags are put there for the duration of the command.
    command.__annotations__["cfg"] = config_class
    wrapped = parser.wrap()(command)
    saved = sys.argv
    sys.argv = [prog, *args]
    try:
        return wrapped()
    finally:
        sys.argv = saved


def configure_logging(verbose: bool = False) -> None:
    """INFO (DEBUG with ``verbose``) log lines as ``LEVEL name: message``."""
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
