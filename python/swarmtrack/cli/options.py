"""Options shared by `track`, `compare` and `demo`: TOML config files, tracker options, data set options.

Every option of those commands has the default None on the command line; the value used is the command
line's if given, else the TOML file's (`--config FILE`: top-level keys, or a table named after the command,
keys spelled as the long options without dashes: `budget = 500`, `noise_levels = [0, 0.5]`), else the
built-in default. So a config file never overrides what was typed.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from swarmtrack.cli import UserError

HUMANEVA_KEYS = ("subject", "action", "trial", "partition", "cameras")
VIDEO_KEYS = ("scale", "shape", "initial_pose", "person_masks", "keypoints")


def load_toml(path, command, allowed) -> dict:
    """The settings of a TOML file for command (top level and the [command] table), checked against allowed."""
    try:
        import tomllib
    except ModuleNotFoundError:                     # Python < 3.11
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise UserError("--config needs Python 3.11 (tomllib) or the tomli package") from None
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"--config: {path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"--config: {path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"--config: {path}: not valid TOML: {exc}") from None
    tables = {"track", "compare", "demo"}
    settings = {k: v for k, v in data.items() if k not in tables}
    section = data.get(command, {})
    if not isinstance(section, dict):
        raise UserError(f"--config: {path}: [{command}] must be a table")
    settings.update(section)
    settings = {k.replace("-", "_"): v for k, v in settings.items()}
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise UserError(f"--config: {path}: unknown setting(s) {', '.join(unknown)} for `swarmtrack {command}` "
                        f"(known: {', '.join(sorted(allowed))})")
    return settings


def resolve(args, command, defaults) -> dict:
    """{name: value} for every option in defaults: command line, else config file, else default."""
    config = load_toml(args.config, command, defaults) if getattr(args, "config", None) else {}
    out = {}
    for name, default in defaults.items():
        given = getattr(args, name, None)
        if given is not None and given != []:
            out[name] = given
        elif name in config:
            out[name] = config[name]
        else:
            out[name] = default
    return out


def parse_value(text):
    """A tracker option's value from the command line: bool, int, float or string."""
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def key_values(items, flag) -> dict:
    """Repeated KEY=VALUE strings of option flag (or a TOML table, as it is) -> {key: parsed value}."""
    if isinstance(items, dict):
        return dict(items)
    options = {}
    for item in items or []:
        key, sep, value = str(item).partition("=")
        if not sep or not key.strip():
            raise UserError(f"{flag}: expected KEY=VALUE, got {item!r}")
        options[key.strip().replace("-", "_")] = parse_value(value)
    return options


def tracker_options(items, algorithms) -> dict:
    """KEY=VALUE strings (or a TOML table) -> options checked against every chosen strategy's options class."""
    from swarmtrack.trackers import ALGORITHMS as CLASSES
    options = key_values(items, "--option")
    for reserved in ("seed", "budget"):
        if reserved in options:
            raise UserError(f"--option {reserved}: use --{reserved} instead")
    for alg in algorithms:
        cls = CLASSES[alg][1]
        try:
            cls(**options)
        except TypeError:
            default = cls()
            known = sorted(default.to_dict()) if hasattr(default, "to_dict") else \
                [k for k in dir(default) if not k.startswith("_") and not callable(getattr(default, k))]
            bad = [k for k in options if k not in known]
            raise UserError(f"--option: {', '.join(bad) or 'a value'} is not an option of {alg} "
                            f"({cls.__name__}: {', '.join(known)})") from None
        except ValueError as exc:
            raise UserError(f"--option: {alg}: {exc}") from None
    return options


def likelihood_options(items) -> dict:
    """KEY=VALUE strings (or a TOML table) -> options of st.LikelihoodOptions, checked."""
    import swarmtrack as st
    options = key_values(items, "--likelihood")
    if "threads" in options:
        raise UserError("--likelihood threads: use --threads instead")
    known = [k for k in sorted(st.LikelihoodOptions().to_dict()) if k != "threads"]
    bad = [k for k in options if k not in known]
    if bad:
        raise UserError(f"--likelihood: {', '.join(bad)}: not a likelihood option (known: {', '.join(known)})")
    try:
        st.LikelihoodOptions(**options)
    except (TypeError, ValueError) as exc:
        raise UserError(f"--likelihood: {exc}") from None
    return options


def parse_frames(value):
    """--frames N (the first N) or START:STOP -> int or (start, stop)."""
    if value is None or isinstance(value, int):
        return value
    if isinstance(value, (list, tuple)) and len(value) == 2:
        return (int(value[0]), int(value[1]))
    text = str(value)
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            return (int(a), int(b))
        return int(text)
    except ValueError:
        raise UserError(f"--frames: expected N or START:STOP, got {value!r}") from None


def parse_list(value, kind, what):
    """'a,b,c' or a list -> [kind(a), ...]."""
    if value is None:
        return None
    items = value if isinstance(value, (list, tuple)) else [x for part in str(value).split(",")
                                                             for x in [part.strip()] if x]
    if isinstance(value, (list, tuple)):
        items = [x for v in items for x in str(v).split(",") if x.strip()]
    try:
        return [kind(str(x).strip()) for x in items]
    except ValueError:
        raise UserError(f"{what}: expected a comma-separated list, got {value!r}") from None


def add_dataset_options(p):
    g = p.add_argument_group("HumanEva (only for a HumanEva root)")
    g.add_argument("--subject", help="subject, e.g. S1")
    g.add_argument("--action", help="action, e.g. Walking")
    g.add_argument("--trial", type=int, help="trial number (1-3)")
    g.add_argument("--partition", help="official frame range: Train, Validate or Test")
    g.add_argument("--cameras", help="comma-separated camera names, e.g. C1,C2,C3 (default: every synchronised one)")
    v = p.add_argument_group("video projects (only for a Pose2Sim folder: calibration/ and videos/)")
    v.add_argument("--scale", type=float, metavar="S",
                   help="working resolution as a factor of the videos' (default: the factor that gives the Brown "
                        "data's 644 x 488 pixels per view)")
    v.add_argument("--shape", metavar="FILE",
                   help="the subject's BodyShapeParameters.txt (default: the built-in model scaled to the height of "
                        "the subject's visual hull)")
    v.add_argument("--initial-pose", metavar="FILE",
                   help="InitialPose.txt for the first frame (default: a global search from the silhouettes)")
    v.add_argument("--person-masks", action="store_true", default=None,
                   help="add BlazePose's person masks to the foreground: they see a limb that never moves (needs "
                        "`swarmtrack fetch-models`; docs/real-video.md says what they change)")
    v.add_argument("--keypoints", action=argparse.BooleanOptionalAction, default=None,
                   help="BlazePose's joints in every view as 2D keypoints of the likelihood (its keypoint term; "
                        "default: whenever `swarmtrack fetch-models` fetched the models and ai-edge-litert is "
                        "installed; docs/real-video.md)")


def load_options(settings) -> dict:
    out = {k: settings.get(k) for k in HUMANEVA_KEYS + VIDEO_KEYS if settings.get(k) is not None}
    for k in ("shape", "initial_pose"):
        if k in out:
            path = Path(out[k])
            if not path.is_file():
                raise UserError(f"--{k.replace('_', '-')}: {path}: file not found")
            out[k] = str(path.resolve())
    if "cameras" in out:
        out["cameras"] = parse_list(out["cameras"], str, "--cameras")
    return out


def check_dataset(dataset, options) -> None:
    """One-line errors for a data set that does not exist, is no known layout, or gets options it cannot take."""
    from swarmtrack import dataspec
    from swarmtrack.errors import FormatError
    if dataspec.is_synthetic(dataset):
        dataspec.parse_synthetic(dataset)
        if options:
            kind = "HumanEva" if next(iter(options)) in HUMANEVA_KEYS else "video-project"
            raise UserError(f"--{next(iter(options)).replace('_', '-')}: {kind} options do not apply to the "
                            "synthetic data set")
        return
    path = Path(dataset)
    if not path.exists():
        raise FormatError(path, "data set path does not exist")
    humaneva = [k for k in options if k in HUMANEVA_KEYS]
    video = [k for k in options if k in VIDEO_KEYS]
    if humaneva:
        from swarmtrack.datasets.humaneva_index import detect
        if not detect(path):
            raise UserError(f"--{humaneva[0]}: HumanEva options given, but {path} is not a HumanEva root")
    if video:
        from swarmtrack.datasets.pose2sim import detect
        if not detect(path):
            raise UserError(f"--{video[0].replace('_', '-')}: a video-project option, but {path} is not a Pose2Sim "
                            "project (calibration/ with a .toml or .qca.txt, and videos/)")
        if "scale" in options and not 0 < float(options["scale"]) <= 1:
            raise UserError(f"--scale: expected a factor in (0, 1], got {options['scale']:g}")


def common_arguments(p):
    p.add_argument("--budget", type=int, metavar="N",
                   help="likelihood evaluations per frame, the same for every strategy (default 1000: PF 1000 "
                        "particles, APF 5 layers x 200, PSOPF/APSOPF 50 particles x up to 20 iterations)")
    p.add_argument("--frames", metavar="N|START:STOP", help="track the first N frames, or frames START..STOP-1 "
                   "(default: all)")
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="a tracker option (repeatable), e.g. --option alpha0=0.7 --option early_stop=false; "
                        "see the options classes (st.ApsoOptions() etc.) for names")
    p.add_argument("--preset", choices=("default", "paper"), default=None,
                   help="tracker settings to start from: default (what measured best on the accuracy suite) or "
                        "paper (the paper's settings); --option values go on top (default: default)")
    p.add_argument("--config", metavar="FILE", help="read options from a TOML file (command-line options win)")
    p.add_argument("--quiet", action="store_true", default=None, help="no progress bars or summary")


def whole_number(name, value, minimum=1):
    """The integer value of option --name, at least minimum (UserError otherwise)."""
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise UserError(f"--{name}: expected a whole number, got {value!r}") from None
    if v < minimum:
        raise UserError(f"--{name}: expected {'a positive number' if minimum == 1 else f'at least {minimum}'}, got {v}")
    return v


RAW = argparse.RawDescriptionHelpFormatter
