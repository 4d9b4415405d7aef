"""servobench from Python: the registries, episodes and sweeps as the command line runs
them, twist laws that are Python callables in this process, and sweep folders as records.

    import servobench
    servobench.laws()                       # every law, its parameters (path, type, default, range, doc)
    record = servobench.run({"scenario": "free_camera", "controller": {"name": "point_ibvs"}})
    record = servobench.run(config, law=my_law)   # my_law(obs) -> the twist of E, 6 numbers
    servobench.sweep("spec.json", out="sweep", jobs=2)
    records = servobench.load("sweep")      # records.summary, iter(records), records.frame()

A record is the dict `servobench run` writes for the same configuration (docs/python.md).
"""
import contextlib
import json
import os
import pathlib
import tempfile

# an installed package (PREFIX/lib/python3.X/dist-packages/servobench) finds the models in
# PREFIX/share/servobench/models; a build tree's module knows its source tree's
_installed_models = pathlib.Path(__file__).resolve().parents[4] / "share" / "servobench" / "models"
if "SERVOBENCH_MODELS" not in os.environ and _installed_models.is_dir():
    os.environ["SERVOBENCH_MODELS"] = str(_installed_models)

from . import _servobench  # noqa: E402
from . import env as _env  # noqa: E402
from .env import Env, make, config_json as _config_json  # noqa: E402
from .vector import VectorEnv, vector  # noqa: E402
from .datasets import collect, load_dataset  # noqa: E402

__all__ = ["scenarios", "laws", "metrics", "image_perturbations", "run", "sweep", "suite", "load", "Records", "law_name", "make", "Env", "vector",
           "VectorEnv", "collect", "load_dataset", "LawTimedOut"]

LawTimedOut = _servobench.LawTimedOut   # raised in an in-process law that overran its timeout_s


def scenarios():
    """Every scenario: name, description, the command its laws give (twist or
    tcp_increment), its default law, ideal_perception, its parameters (path, type, default,
    range, doc), its own spec keys and its metrics (as `servobench describe --json`)."""
    return json.loads(_servobench.scenarios())


def laws():
    """Every law: name, kind (twist or tcp_increment), description, parameters and, for a
    twist law, what it observes at its defaults (needs)."""
    return json.loads(_servobench.laws())


def metrics():
    """Every declared metric: name, unit, better (lower, higher, neither), gated with its
    abs and rel tolerances, description."""
    return json.loads(_servobench.metrics())


def image_perturbations():
    """Every image perturbation: name, description, stage (where in the making of an
    image it acts, the order they are applied in) and its fields, keys of
    episode.perturbation.image (path, type, default, range, doc)."""
    return json.loads(_servobench.image_perturbations())


def _idle():
    if _env.in_flight() is not None:
        raise RuntimeError("an environment's episode is in flight in this process: close() it (or let it end) first")


@contextlib.contextmanager
def _allowed(allow_commands, allow_plugins):
    """What the call may run of what its configuration, spec or folder names, as the command
    line's --allow-commands and --allow-plugins: external laws' commands and plug-ins are
    data that people share, refused unless allowed (the default). Restored afterwards."""
    for name, value in (("allow_commands", allow_commands), ("allow_plugins", allow_plugins)):
        if not isinstance(value, bool):
            raise ValueError(f"{name} is {value!r}, not True or False")
    _servobench.set_policy(allow_commands, allow_plugins)
    try:
        yield
    finally:
        _servobench.set_policy(False, False)


def law_name(law):
    """The name a record gives a Python law: its module and qualified name."""
    module = getattr(law, "__module__", None) or type(law).__module__
    qualname = getattr(law, "__qualname__", None) or type(law).__qualname__
    return f"{module}.{qualname}"


def _bind(config, law):
    """config with its controller the in-process law `law`, which the loop will call."""
    name = law_name(law)
    controller = dict(config.get("controller", {}))
    if controller.get("name", "python") != "python":
        raise ValueError(f"$.controller.name: '{controller['name']}' with law=: an in-process law is 'python'")
    controller["name"] = "python"
    controller["callable"] = name
    # what the callable declares it sees, unless the configuration says
    for key in ("images", "depth"):
        if key not in controller and hasattr(law, key):
            controller[key] = getattr(law, key)
    _servobench.bind_law(name, law)
    return {**config, "controller": controller}, name


def run(config, law=None, allow_commands=False, allow_plugins=False):
    """One episode of `config` (a dict: scenario, controller, episode, scenario_params,
    seed), its record as a dict, the same as `servobench run` writes for it.

    law: a callable obs -> twist (6 numbers: v, ω of E in m/s, rad/s), run as the twist
    law "python" in this process each control cycle. obs holds protocol 2's observation
    (docs/extending.md) as Python objects: cycle, period_s, cameras, points and
    desired_points (per camera, [u, v] per point), calibration (per camera), blobs where
    they have axes, depth_prior_m with depth "scalar", true_points_E and depth_m with
    "dense"; with images, `images` and `desired_images`: per camera an H×W×3 uint8 RGB
    numpy array (read-only). The callable declares what it sees by attributes `images`
    (bool) and `depth` ("none", "scalar", "dense"), or the configuration's controller
    does. What it raises ends the episode with reason controller_error; a call that takes
    longer than the controller's timeout_s (10 s unless it says) ends it as timeout.

    allow_commands, allow_plugins: as the command line's --allow-commands and
    --allow-plugins. A configuration is data (a shared record's, say): its external law's
    command runs only with allow_commands=True, else ValueError names it.
    """
    _idle()
    name = None
    if law is not None:
        config, name = _bind(config, law)
    try:
        text = _config_json(config)
        with _allowed(allow_commands, allow_plugins):
            return json.loads(_servobench.run(text))
    finally:
        if name is not None:
            _servobench.unbind_law(name)


def sweep(spec=None, out=None, jobs=0, force=False, laws=None, allow_commands=False, allow_plugins=False):
    """Every episode of a sweep spec (a path or a dict; None: the default spec) into the
    folder `out`, in `jobs` worker processes (0: the CPUs this process may use), as
    `servobench sweep` runs it; returns load(out).

    laws: {name: callable} in-process laws the spec's controllers name as
    {"name": "python", "callable": name} (the workers are forked from this process, so
    they call the same callables). allow_commands, allow_plugins: as the command line's
    --allow-commands and --allow-plugins (the spec's or folder's external commands and
    plug-ins run only when allowed)."""
    if out is None:
        raise ValueError("sweep: out (the sweep's folder) is required")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ValueError(f"sweep: jobs is {jobs!r}, a number of workers (0: one per CPU)")
    _idle()
    bound = []
    try:
        for name, law in (laws or {}).items():
            _servobench.bind_law(name, law)
            bound.append(name)
        with _allowed(allow_commands, allow_plugins):
            if isinstance(spec, dict):
                text = _config_json(spec)
                with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
                    f.write(text)
                    path = f.name
                try:
                    _servobench.sweep(path, str(out), jobs, force)
                finally:
                    os.unlink(path)
            else:
                _servobench.sweep("" if spec is None else str(spec), str(out), jobs, force)
    finally:
        for name in bound:
            _servobench.unbind_law(name)
    return load(out)


def suite(out, controllers, suite="servobench-v1", quick=False, jobs=0, allow_commands=False, allow_plugins=False):
    """Runs a suite (docs/suite.md) for these laws into the sweep folder `out`, as
    `servobench suite run` does, and returns its scorecard (also out/scorecard.json).

    controllers: each a built-in law's name, a spec's controller entry (a dict), or a Python
    callable (alone, or as an entry's "callable" with the python law's other parameters:
    {"callable": f, "depth": "dense"}), which runs in this process as the law {"name":
    "python", "callable": its module and qualified name} (twist laws: the observation as
    numpy arrays). The tasks a
    law cannot take are left out for it: returned as scorecard["not_applicable"].
    allow_commands, allow_plugins: as the command line's (an external law's command runs
    only with allow_commands=True)."""
    entries, laws = [], {}
    for c in controllers:
        if callable(c):
            c = {"callable": c}
        if isinstance(c, dict) and callable(c.get("callable")):   # {"callable": f, "depth": "dense", ...}
            name = law_name(c["callable"])
            laws[name] = c["callable"]
            c = {**c, "name": "python", "callable": name}
        entries.append(c)
    bound = []
    try:
        for name, law in laws.items():   # bound while the spec is made: its probes name them
            _servobench.bind_law(name, law)
            bound.append(name)
        with _allowed(allow_commands, allow_plugins):
            spec_text, not_applicable = _servobench.suite_spec(suite, _config_json(entries), bool(quick))
    finally:
        for name in bound:
            _servobench.unbind_law(name)
    sweep(json.loads(spec_text), out=out, jobs=jobs, laws=laws, allow_commands=allow_commands,
          allow_plugins=allow_plugins)
    card = json.loads(_servobench.scorecard(str(out)))
    card["not_applicable"] = list(not_applicable)
    return card


class Records:
    """A sweep folder's records, read as they are asked for (10^5 records never sit in
    memory at once): `summary` (summary.json), iteration over the episode records, and
    `frame()`: one row per episode, its configuration and metrics flattened to columns
    ("config.controller.name", "config.scenario_params.start.t_m",
    "metrics.final_position_error_mm"; lists as tuples, so that one can group by them)."""

    def __init__(self, folder):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"no sweep folder '{folder}'")
        self._paths = None

    @property
    def summary(self):
        path = self.folder / "summary.json"
        return json.loads(path.read_text()) if path.exists() else None

    def paths(self):
        """The record files, as the summary reads them: episodes/*.json by name, then
        records/*.jsonl (the cluster's layout) by name."""
        if self._paths is None:
            self._paths = sorted(self.folder.glob("episodes/*.json")) + sorted(self.folder.glob("records/*.jsonl"))
        return self._paths

    def __iter__(self):
        for path in self.paths():
            if path.suffix != ".jsonl":
                yield json.loads(path.read_text())
                continue
            with open(path) as f:
                lines = f.read().split("\n")
            for i, line in enumerate(lines):
                if not line.strip():
                    continue
                try:
                    yield json.loads(line)
                except json.JSONDecodeError:
                    if i < len(lines) - 1:   # only a last line may be torn (a task killed mid-write)
                        raise

    def __len__(self):
        if any(p.suffix == ".jsonl" for p in self.paths()):
            return sum(1 for _ in self)
        return len(self.paths())

    def rows(self, trace=False):
        """Each record flattened (its trace left out unless asked for)."""
        for record in self:
            row = {}
            _flatten("config", record.get("config", {}), row)
            _flatten("metrics", record.get("metrics", {}), row)
            if "id" in record:
                row["id"] = record["id"]
            if trace and "trace" in record:
                row["trace"] = record["trace"]
            yield row

    def frame(self, trace=False):
        """A pandas DataFrame of rows() (pandas imported here, not at import)."""
        import pandas

        return pandas.DataFrame.from_records(list(self.rows(trace)))


def _flatten(prefix, value, row):
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, row)
    elif isinstance(value, list):
        row[prefix] = _hashable(value)   # a column one can group by (gains, poses)
    else:
        row[prefix] = value


def _hashable(value):
    return tuple(_hashable(v) for v in value) if isinstance(value, list) else value


def load(folder):
    """A sweep folder's records (Records)."""
    return Records(folder)

