"""Campaigns: labelled datasets from recipes — sampled scenarios, solved in parallel, written as
Parquet shards with a manifest, reproducible from one seed and resumable after a kill.

A recipe (``datasets/*.toml``) names a base scenario and how to vary it:

- ``[parameters]``: dotted scenario keys → a value or a distribution table
  (``{uniform = [a, b]}``, ``{normal = [μ, σ], min = …, max = …}`` (truncated), ``{loguniform = [a, b]}``,
  ``{integers = [a, b]}`` (inclusive), ``{choice = [...], weights = [...]}``, ``{grid = [...]}``);
- ``sampling = "random"`` (``crossings`` draws), ``"grid"`` (product of the grid lists) or ``"zip"``;
- ``[[damage]]`` / ``[[hanging_sleepers]]``: present with ``probability``, fields as distributions
  (stiffness loss: ``location_m``, ``extent_m``, ``severity`` = 1 − factor; crack: ``x_m``,
  ``depth_ratio``, ``section_depth_m``; hanging sleepers: ``from_bridge``, ``count``, ``gap_m``);
- ``[splits]``: fractions (``train = 0.8`` …) or a hold-out rule (``hold_out = "train.speed_km_h"``,
  ``test = [150, 170]``: crossings whose value lies in the range go to ``test``);
- ``noise_realisations``: sensor noise draws per solve (no new solve for each);
- ``trains_per_state``: trains per bridge state (bridge, track, environment, damage drawn once per
  state; ``train.*`` and ``irregularity.*`` per train). Every key: the user guide's recipe table.

Seeds: ``SeedSequence(seed).spawn(n_states)``; each state's child spawns one child for the state's
draws and one per train (its parameters, irregularity seed and sensor seeds), so a crossing does
not depend on the worker that ran it. Workers run whole states (one model and factorisation per
state) and write their rows as parts into the output store; the manifest records every solve.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import itertools
import json
import logging
import math
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .recipe_checks import check_recipe
from .tomlfile import read_toml
from .ownership import claim, fingerprint, locked, write_marker
from .storage import Store
from .errors import ScenarioError, check_keys, require, unknown_name
from .scenario import Scenario
from .writers.parquet import (Crossing, _write, crossings_table, dataset_card, signals_table,
                              write_metadata)

log = logging.getLogger(__name__)

RECIPE_KEYS = {"name", "description", "base", "sampling", "crossings", "seed", "parameters", "damage",
               "hanging_sleepers", "splits", "noise_realisations", "sensors", "shard_size",
               "trains_per_state"}
PER_TRAIN = ("train.", "irregularity.")   # parameters drawn per crossing; the rest per bridge state
DISTRIBUTIONS = {"uniform", "normal", "loguniform", "integers", "choice", "grid"}


def draw(spec, rng: np.random.Generator, field: str):
    """One value of a recipe distribution (a plain value is fixed)."""
    if not isinstance(spec, dict):
        return spec
    kinds = [k for k in spec if k in DISTRIBUTIONS]
    if len(kinds) != 1:
        bad = [k for k in spec if k not in DISTRIBUTIONS | {"min", "max", "weights"}]
        if bad:
            raise unknown_name(f"{field}", bad[0], DISTRIBUTIONS)
        return spec                                           # a plain table value
    kind = kinds[0]
    arg = spec[kind]
    if kind == "uniform":
        return float(rng.uniform(*arg))
    if kind == "loguniform":
        return float(np.exp(rng.uniform(np.log(arg[0]), np.log(arg[1]))))
    if kind == "integers":
        return int(rng.integers(arg[0], arg[1] + 1))
    if kind == "choice":
        w = spec.get("weights")
        p = None if w is None else np.asarray(w, float) / np.sum(w)
        return arg[int(rng.choice(len(arg), p=p))]
    if kind == "normal":
        lo, hi = spec.get("min", -math.inf), spec.get("max", math.inf)
        for _ in range(10000):                                 # truncated by rejection
            x = float(rng.normal(*arg))
            if lo <= x <= hi:
                return x
        raise ScenarioError(f"{field}: the truncated normal {arg} in [{lo}, {hi}] has no mass")
    raise ScenarioError(f"{field}: 'grid' values need sampling = \"grid\" or \"zip\"")


def _set(data: dict, dotted: str, value) -> None:
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value


def _get(data: dict, dotted: str):
    node = data
    for k in dotted.split("."):
        node = node[k]
    return node


@dataclass(frozen=True)
class Task:
    """One solve: its scenario (as a TOML-like dict), the crossings it yields and their seeds."""

    solve: int
    crossing_ids: tuple[int, ...]
    splits: tuple[str, ...]
    scenario: dict
    sensor_seeds: tuple[int, ...]
    recording: tuple | None = None      # (store root, relative path) of this solve's .rrd


@dataclass(frozen=True)
class Recipe:
    name: str
    description: str
    base: dict
    sampling: str
    crossings: int
    seed: int
    parameters: dict
    damage: tuple
    hanging_sleepers: tuple
    splits: dict
    noise_realisations: int
    shard_size: int
    trains_per_state: int = 1


def load_recipe(path: str | Path) -> Recipe:
    path = Path(path)
    return recipe_from_dict(read_toml(path, "recipe file"), path.parent)


def recipe_from_dict(data: dict, base_dir: Path | None = None) -> Recipe:
    check_keys("recipe", data, RECIPE_KEYS)
    base = data.get("base", {})
    require(isinstance(base, (str, dict)), "recipe.base", base, "a scenario table or a scenario file name")
    if isinstance(base, str):
        base_path = (base_dir / base) if base_dir else Path(base)
        if not base_path.is_file():
            raise ScenarioError(f"recipe.base: {base!r} does not exist")
        base_dir_scenario = base_path.parent
        base = read_toml(base_path, "recipe.base")
        irr = base.get("irregularity", {})
        if irr.get("file") and not Path(irr["file"]).is_absolute():
            irr["file"] = str((base_dir_scenario / irr["file"]).resolve())
    check_recipe(data, base)
    base = copy.deepcopy(base)
    if "sensors" in data:
        base["sensors"] = data["sensors"]
    sampling = data.get("sampling", "random")
    require(sampling in ("random", "grid", "zip"), "recipe.sampling", sampling, "'random', 'grid' or 'zip'")
    splits = data.get("splits", {"train": 1.0})
    r = Recipe(name=data.get("name", "campaign"), description=data.get("description", ""), base=base,
               sampling=sampling, crossings=int(data.get("crossings", 1)), seed=int(data.get("seed", 0)),
               parameters=dict(data.get("parameters", {})), damage=tuple(data.get("damage", ())),
               hanging_sleepers=tuple(data.get("hanging_sleepers", ())), splits=splits,
               noise_realisations=int(data.get("noise_realisations", 1)),
               shard_size=int(data.get("shard_size", 100)),
               trains_per_state=data.get("trains_per_state", 1))
    require(r.crossings >= 1, "recipe.crossings", r.crossings, ">= 1")
    require(isinstance(r.trains_per_state, int) and r.trains_per_state >= 1, "recipe.trains_per_state",
            r.trains_per_state, "an integer >= 1")
    require(r.noise_realisations >= 1, "recipe.noise_realisations", r.noise_realisations, ">= 1")
    return r


def _grid_points(recipe: Recipe) -> list[dict]:
    keys = [k for k, v in recipe.parameters.items() if isinstance(v, dict) and "grid" in v]
    lists = [recipe.parameters[k]["grid"] for k in keys]
    if recipe.sampling == "zip":
        n = {len(v) for v in lists}
        require(len(n) <= 1, "recipe.parameters", "grid lists of lengths " + str(sorted(n)),
                "equal lengths with sampling = 'zip'")
        combos = list(zip(*lists)) if lists else [()]
    else:
        combos = list(itertools.product(*lists))
    return [dict(zip(keys, c)) for c in combos]


def _damage(entry: dict, rng, field: str) -> dict | None:
    entry = dict(entry)
    p = entry.pop("probability", 1.0)
    if rng.random() >= p:
        return None
    kind = entry.pop("type", "stiffness_loss")
    values = {k: draw(v, rng, f"{field}.{k}") for k, v in entry.items()}
    if kind == "stiffness_loss":
        check_keys(field, values, {"location_m", "extent_m", "severity"})
        c, e = values["location_m"], values.get("extent_m", 2.0)
        return {"type": kind, "x_start_m": c - e / 2, "x_end_m": c + e / 2, "factor": 1 - values["severity"]}
    return {"type": kind, **values}


def _split_of(recipe: Recipe, scenario: dict, u: float) -> str:
    rule = recipe.splits
    if "hold_out" in rule:
        value = _get(scenario, rule["hold_out"])
        for name, rng_ in rule.items():
            if name != "hold_out" and rng_[0] <= value <= rng_[1]:
                return name
        return "train"
    names = list(rule)
    edges = np.cumsum([rule[n] for n in names])
    require(abs(edges[-1] - 1) < 1e-9, "recipe.splits", rule, "fractions that sum to 1")
    return names[int(np.searchsorted(edges, u, side="right"))] if u < edges[-1] else names[-1]


def _per_train(key: str) -> bool:
    return key.startswith(PER_TRAIN)


def plan(recipe: Recipe) -> list[Task]:
    """All solves of a recipe, in order, with their parameters and seeds (no solving).

    Solves come in bridge states of ``trains_per_state`` consecutive trains: the state draws the
    bridge, track, environment and damage parameters (and a fraction split) once; each train
    draws the ``train.*`` and ``irregularity.*`` parameters, its irregularity seed and its sensor
    seeds. Seeds: ``SeedSequence(seed).spawn(n_states)``, each state's child spawning one child
    for the state and one per train. Grid values apply per solve (a grid over a bridge key gives
    each solve its own bridge, whatever ``trains_per_state``).
    """
    points = _grid_points(recipe) if recipe.sampling in ("grid", "zip") else [{}] * recipe.crossings
    per = recipe.trains_per_state
    states = np.random.SeedSequence(recipe.seed).spawn(-(-len(points) // per))
    tasks = []
    for s_index, state_seq in enumerate(states):
        state_seq, *train_seqs = state_seq.spawn(per + 1)
        rng = np.random.default_rng(state_seq)
        state = {key: draw(spec, rng, f"recipe.parameters.{key!r}")
                 for key, spec in recipe.parameters.items()
                 if not _per_train(key) and not (isinstance(spec, dict) and "grid" in spec)}
        damage = [d for j, e in enumerate(recipe.damage)
                  if (d := _damage(e, rng, f"recipe.damage[{j}]")) is not None]
        hanging = []
        for j, e in enumerate(recipe.hanging_sleepers):
            e = dict(e)
            if rng.random() < e.pop("probability", 1.0):
                hanging.append({k: draw(v, rng, f"recipe.hanging_sleepers[{j}].{k}") for k, v in e.items()})
        u_split = float(rng.random())
        for j, child in enumerate(train_seqs):
            i = s_index * per + j
            if i >= len(points):
                break
            tasks.append(_task(recipe, i, points[i], state, damage, hanging, u_split, child))
    return tasks


def _task(recipe: Recipe, i: int, point: dict, state: dict, damage: list, hanging: list,
          u_split: float, child: np.random.SeedSequence) -> Task:
    rng = np.random.default_rng(child)
    data = copy.deepcopy(recipe.base)
    for key, spec in recipe.parameters.items():
        if key in point:
            value = point[key]
        elif _per_train(key):
            value = draw(spec, rng, f"recipe.parameters.{key!r}")
        else:
            value = state[key]
        _set(data, key, value)
    if damage:
        data.setdefault("bridge", {})["damage"] = data.get("bridge", {}).get("damage", []) + copy.deepcopy(damage)
    if hanging:
        data.setdefault("track", {})["hanging_sleepers"] = copy.deepcopy(hanging)
    irr = data.setdefault("irregularity", {})
    if irr.get("psd", "smooth") != "smooth" and not irr.get("file"):
        irr["seed"] = int(child.generate_state(1, np.uint32)[0])
    data["name"] = f"{recipe.name}-{i:05d}"
    k = recipe.noise_realisations
    seeds = tuple(int(s) for s in child.generate_state(k + 1, np.uint32)[1:])
    split = _split_of(recipe, data, u_split)
    return Task(i, tuple(range(i * k, (i + 1) * k)), (split,) * k, data, seeds)


# Cost model of a solve on one core (measured with tests/benchmarks/bench_campaign.py on the
# 2-core development machine): time stepping per DOF and step, the rest of a crossing (wheel
# kinematics, static state, post-processing, sensors, Parquet), and a bridge state's shared
# model, factorisation and influence lines.
SECONDS_PER_DOF_STEP = 1.9e-8
SECONDS_PER_SOLVE = 0.07
SECONDS_PER_STATE = 0.09


def estimated_dofs(layout) -> int:
    """Infrastructure DOFs of a layout (rail and bridge w, θ per node, two per sleeper), ±5 %."""
    return 2 * (layout.rail_elements + 1) + 2 * layout.n_sleepers + 2 * (layout.bridge_elements + 1)


def validate(recipe: Recipe, tasks: list[Task]) -> dict:
    """Build every scenario before any work; samples per sensor, time and size estimates."""
    from .simulation import layout_of
    from .solver.newmark import time_grid

    samples = 0
    cpu_s = SECONDS_PER_STATE * -(-len(tasks) // recipe.trains_per_state)
    n_samples: dict[str, int] = {}
    for t in tasks:
        try:
            sc = Scenario.from_dict(t.scenario)
        except ScenarioError as err:
            raise ScenarioError(f"recipe {recipe.name!r}, crossing {t.solve}: {err}") from None
        sol = sc.solver
        layout = layout_of(sc)
        t_s = time_grid(layout.travel_m, sc.speed_m_s, sol.max_frequency_hz, sol.dt_s, sol.ttb2d_compat)
        cpu_s += SECONDS_PER_SOLVE + SECONDS_PER_DOF_STEP * len(t_s) * estimated_dofs(layout)
        for s in sc.sensors:
            k = int(math.floor(t_s[-1] * s.rate_hz + 1e-9)) + 1
            n_samples[s.id] = max(n_samples.get(s.id, 0), k)
            samples += k * len(t.crossing_ids)
    n = sum(len(t.crossing_ids) for t in tasks)
    return {"solves": len(tasks), "crossings": n, "estimated_cpu_s": cpu_s,
            "estimated_bytes": 8 * samples, "n_samples": n_samples}


@dataclass(frozen=True, eq=False)
class LiteResult:
    """What a worker sends back: enough to write a dataset row (no model matrices)."""

    scenario: Scenario
    observations: tuple
    label_record: dict
    dt_s: float
    n_steps: int
    contact_lost: bool

    def labels(self) -> dict:
        return self.label_record


def run_task(task: Task, runner=None):
    """Solve one task and draw its noise realisations; errors come back as strings.

    ``runner``: a `simulation.CrossingRunner` shared with the neighbouring tasks, so tasks of
    one bridge state reuse its model and factorisations."""
    from .sensors import observe_realisations
    from .simulation import CrossingRunner

    try:
        sc = Scenario.from_dict(task.scenario)
        r = (runner or CrossingRunner()).run(sc, observe_sensors=False,
                                             quasi_static=bool(task.recording))  # not in the rows
        draws = observe_realisations(r, sc.sensors, task.sensor_seeds)
        if task.recording:
            from .writers.rerun import write_recording

            root, rel = task.recording
            with Store(root).writing(rel) as tmp:
                write_recording(dataclasses.replace(r, observations=draws[0]), tmp,
                                recording_id=f"crossing-{task.crossing_ids[0]:05d}")
        labels = r.labels()
        return [Crossing(cid, split, LiteResult(sc, obs, labels, r.dt_s, r.n_steps, r.contact_lost))
                for cid, split, obs in zip(task.crossing_ids, task.splits, draws)]
    except Exception as err:                                   # recorded, not fatal
        return f"{type(err).__name__}: {err}"


@dataclass(frozen=True)
class PartOutput:
    """Where a worker writes the rows of the solves it ran, and with what card and lengths."""

    root: object                 # a `Store` root (path, URI or (filesystem, path))
    card: dict
    n_samples: dict


def part_name(chunk: list[Task]) -> str:
    return f"{chunk[0].solve:06d}"


def run_tasks(tasks: list[Task], output: PartOutput | None = None) -> list:
    """`run_task` for consecutive tasks in one worker, sharing one `CrossingRunner`.

    With ``output``, the worker writes the rows itself (``parts/signals-NNNNNN.parquet`` and
    ``parts/labels-NNNNNN.parquet``, NNNNNN = the first solve) and returns only each task's
    error string or None, so no signals travel back to the scheduler."""
    from .simulation import CrossingRunner

    runner = CrossingRunner()
    outs = [run_task(t, runner) for t in tasks]
    if output is None:
        return outs
    done = [c for o in outs if not isinstance(o, str) for c in o]
    if done:
        store, name = Store(output.root), part_name(tasks)
        specs = done[0].result.scenario.sensors
        labels = crossings_table(done)
        _write(signals_table(done, specs, output.n_samples, labels), store,
               f"parts/signals-{name}.parquet", output.card, _lists(specs))
        _write(labels, store, f"parts/labels-{name}.parquet", output.card)
    return [o if isinstance(o, str) else None for o in outs]


def _chunks(recipe: Recipe, shard: list[Task]) -> list[list[Task]]:
    """Work units of a shard: whole bridge states (or 4 solves), aligned to the state grid."""
    per = recipe.trains_per_state if recipe.trains_per_state > 1 else 4
    out: list[list[Task]] = []
    for t in shard:
        if out and t.solve // per == out[-1][0].solve // per:
            out[-1].append(t)
        else:
            out.append([t])
    return out


def _warm_up() -> None:
    """Import what a worker needs (run in each new process while the recipe is validated)."""
    from . import simulation  # noqa: F401
    from .sensors import chain  # noqa: F401
    from .writers import parquet  # noqa: F401


def _executor(workers: int, scheduler: str | None):
    if scheduler:
        from dask.distributed import Client

        client = Client(scheduler)
        return lambda fn, items: client.map(fn, items), client
    if workers <= 1:
        return lambda fn, items: map(fn, items), None
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"))
    return lambda fn, items: pool.map(fn, items), pool


def _gather(results):
    """Results in order, whether they are values or (Dask) futures."""
    for r in results:
        yield r.result() if hasattr(r, "result") and callable(r.result) else r


MANIFEST = "manifest.parquet"


def _read_manifest(store: Store) -> dict[int, dict]:
    """The manifest's rows by solve; a damaged manifest is reported and every solve redone."""
    if not store.exists(MANIFEST):
        return {}
    try:
        return {r["solve"]: r for r in store.read_table(MANIFEST).to_pylist()}
    except (pa.ArrowException, OSError) as err:
        log.warning("%s: %s is unreadable (%s); redoing every solve", store, MANIFEST, err)
        return {}


def _write_manifest(store: Store, rows: dict[int, dict]) -> None:
    with store.writing(MANIFEST) as tmp:
        pq.write_table(pa.Table.from_pylist([rows[k] for k in sorted(rows)]), tmp)


def recipe_fingerprint(recipe: Recipe, tasks: list[Task]) -> str:
    """SHA-256 of the resolved recipe and its plan: what a resume must match (the shard size
    only regroups the same rows and is left out)."""
    described = {k: v for k, v in dataclasses.asdict(recipe).items() if k != "shard_size"}
    return fingerprint(itertools.chain([described], ((t.solve, t.crossing_ids, t.splits, t.scenario,
                                                      t.sensor_seeds) for t in tasks)))


def generate(recipe: Recipe, root, *, workers: int = 1, scheduler: str | None = None,
             progress: bool = True, recordings: int = 0, restart: bool = False) -> dict:
    """Run (or resume) a campaign into ``root`` (a local folder, a URI pyarrow understands such
    as ``s3://bucket/prefix``, or a (pyarrow filesystem, path) pair); returns a summary.

    ``recordings``: write Rerun recordings of the first that many solves to ``root/recordings``.
    The folder must be new, empty or this recipe's dataset (`ttbsense.ownership`); ``restart``:
    start over in a dataset of another recipe (only its own files are removed).
    """
    from tqdm import tqdm

    store = Store(root)
    mapper, closer = _executor(workers, scheduler)
    bar, held = None, ExitStack()
    try:
        if scheduler is None and closer is not None:          # workers import while we validate
            for _ in range(workers):
                closer.submit(_warm_up)
        tasks = plan(recipe)
        fp = recipe_fingerprint(recipe, tasks)
        tasks = [dataclasses.replace(t, recording=(store.spec, f"recordings/crossing-{t.crossing_ids[0]:05d}.rrd"))
                 if t.solve < recordings else t for t in tasks]
        info = validate(recipe, tasks)
        log.info("recipe %s: %d solves, %d crossings", recipe.name, info["solves"], info["crossings"])
        held.enter_context(locked(store))
        claim(store, fp, restart=restart, command="ttbsense generate RECIPE --out DIR")
        manifest = _read_manifest(store)
        shards = [tasks[i:i + recipe.shard_size] for i in range(0, len(tasks), recipe.shard_size)]
        specs = Scenario.from_dict(tasks[0].scenario).sensors
        n_samples = info["n_samples"]
        output = PartOutput(store.spec, dataset_card(recipe.name, [], specs, n_samples, {}, recipe.description),
                            n_samples)
        start = time.perf_counter()
        bar = tqdm(total=len(tasks), disable=not progress, unit="solve", desc=recipe.name)
        for index, shard in enumerate(shards):
            name = f"shard-{index:05d}"
            if _complete(store, manifest, shard, name):
                bar.update(len(shard))
                continue
            chunks = _chunks(recipe, shard)
            errors = _gather(mapper(functools.partial(run_tasks, output=output), chunks))
            for chunk, errs in zip(chunks, errors):
                if any(e is None for e in errs) and not store.exists(f"parts/signals-{part_name(chunk)}.parquet"):
                    errs = ["part file missing after the worker wrote it: is the output filesystem "
                            "shared with the workers? (an in-memory filesystem needs workers = 1)"] * len(chunk)
                for task, err in zip(chunk, errs):
                    manifest[task.solve] = {"solve": task.solve, "crossings": json.dumps(task.crossing_ids),
                                            "split": task.splits[0], "status": "failed" if err else "done",
                                            "error": err or "", "shard": name, "part": part_name(chunk),
                                            "scenario": json.dumps(task.scenario, default=str)}
                    if err:
                        log.warning("crossing %d failed: %s", task.solve, err)
                    bar.update(1)
            _write_manifest(store, manifest)
        summary = _finish(recipe, store, specs, n_samples, {t.solve: manifest[t.solve] for t in tasks},
                          time.perf_counter() - start)
        write_marker(store, fp, True, solves=summary["solves"], failed=summary["failed"])
    finally:
        if bar is not None:
            bar.close()
        if closer is not None:
            (closer.shutdown if hasattr(closer, "shutdown") else closer.close)()
        held.close()
    return summary


def _complete(store: Store, manifest: dict, shard: list[Task], name: str) -> bool:
    """A shard is done when the manifest lists all its solves under it and their parts exist
    (rows of an older layout or version, without a part, are redone)."""
    rows = [manifest.get(t.solve) for t in shard]
    if any(r is None or r.get("shard") != name or (r["status"] == "done" and not r.get("part"))
           for r in rows):
        return False
    return all(store.readable_parquet(f"parts/{kind}-{p}.parquet") for kind in ("signals", "labels")
               for p in {r["part"] for r in rows if r["status"] == "done"})


def _lists(specs) -> list[str]:
    return [c for s in specs for c in (s.id, f"{s.id}_clean")]


def _finish(recipe: Recipe, store: Store, specs, n_samples, manifest, seconds: float) -> dict:
    """Regroup the finished parts into data/{split}-… shards and write the metadata files.

    Streams part by part (in solve order, so each split stays in crossing order): memory holds
    one part and at most one output file's rows per split, whatever the campaign's size."""
    done = [m for m in manifest.values() if m["status"] == "done"]
    owned: dict[str, list[int]] = {}                   # part -> the crossings the manifest gives it
    for m in done:
        owned.setdefault(m["part"], []).extend(json.loads(m["crossings"]))
    parts = sorted(owned, key=int)
    counts: dict[str, int] = {}
    for m in done:
        counts[m["split"]] = counts.get(m["split"], 0) + len(json.loads(m["crossings"]))
    counts = dict(sorted(counts.items()))
    card = dataset_card(recipe.name, [], specs, n_samples, counts, recipe.description)
    rows_per_file = max(recipe.shard_size * recipe.noise_realisations, 1)
    n_files = {k: -(-v // rows_per_file) for k, v in counts.items()}
    pending: dict[str, list] = {k: [] for k in counts}
    written = {k: 0 for k in counts}

    def flush(split: str, final: bool = False) -> None:
        rows = pa.concat_tables(pending[split], promote_options="permissive") if pending[split] else None
        while rows is not None and (rows.num_rows >= rows_per_file or (final and rows.num_rows)):
            _write(rows.slice(0, rows_per_file), store,
                   f"data/{split}-{written[split]:05d}-of-{n_files[split]:05d}.parquet", card, _lists(specs))
            written[split] += 1
            rows = rows.slice(rows_per_file)
        pending[split] = [rows] if rows is not None and rows.num_rows else []

    for part in parts:
        table = _owned(store.read_table(f"parts/signals-{part}.parquet"), owned[part])
        for split in counts:
            rows = table.filter(pa.compute.equal(table["split"], split))
            if rows.num_rows:
                pending[split].append(rows)
                flush(split)
    for split in counts:
        flush(split, final=True)
    current = {f"data/{k}-{i:05d}-of-{n_files[k]:05d}.parquet" for k in counts for i in range(n_files[k])}
    for stale in set(store.list("data")) - current:            # from an earlier layout
        store.delete(stale)
    if parts:
        labels = pa.concat_tables([_owned(store.read_table(f"parts/labels-{p}.parquet"), owned[p])
                                   for p in parts], promote_options="permissive").sort_by("crossing_id")
        write_metadata(store, labels, specs, n_samples, card)
    failed = [m for m in manifest.values() if m["status"] == "failed"]
    return {"recipe": recipe.name, "solves": len(manifest), "failed": len(failed),
            "splits": counts, "seconds": seconds}


def _owned(table: pa.Table, crossing_ids: list[int]) -> pa.Table:
    """The rows of a part that the manifest assigns to it (a rerun with another layout may have
    rewritten some of its solves into a newer part)."""
    table = table.replace_schema_metadata(None)
    return table.filter(pa.compute.is_in(table["crossing_id"], value_set=pa.array(crossing_ids, table["crossing_id"].type)))
