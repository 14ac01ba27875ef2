"""The on-disk store of offline data: a dataset directory of atomically written memmap chunks.

On disk a dataset is a directory::

    metadata.json          scenario, agents, spaces, delta_s, padding sizes, format version
    chunks/<id>/           one memmap TensorDict per recorded episode ("transitions", "steps")
    chunks/<id>/chunk.json provenance of the episode (source, plan, SUMO seed) and the manifest of
                           its files (relative path -> size in bytes)

Chunks are written to a temporary directory and renamed into place, so an interrupted collection
never leaves a half-written chunk, and a resumed one skips the chunks it already has. Reading
checks a chunk's files against its manifest before mapping anything, then its tables against the
spec. :class:`OfflineDataset` also loads the transitions as a TorchRL replay buffer, merges and
splits datasets by episode, and summarizes them.

What ``metadata.json`` holds is :class:`~tsc_algos.data.spec.DatasetSpec`'s; the layout of the
two tables in a chunk (keys, shapes, padding) is :mod:`tsc_algos.data.tables`'.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from tsc_algos.data.spec import DatasetError, DatasetSpec, is_count
from tsc_algos.data.tables import check_tables, with_switch_delays
from tsc_env.util import atomic_write_text, short_repr


class OfflineDataset:
    """A dataset directory: create, append chunks atomically, load, merge, split."""

    def __init__(self, root: str | os.PathLike, spec: DatasetSpec, extra: Mapping | None = None):
        self.root = Path(root)
        self.spec = spec
        self.extra = dict(extra or {})

    # -- creation and writing ----------------------------------------------------------------
    @classmethod
    def create(cls, root: str | os.PathLike, spec: DatasetSpec,
               extra: Mapping | None = None) -> OfflineDataset:
        """Create (or reopen, when the spec matches) a dataset directory."""
        root = Path(root)
        if (root / "metadata.json").exists():
            ds = cls.open(root)
            if ds.spec != spec:
                raise DatasetError(f"{root} holds a dataset of another shape/scenario "
                                   f"({ds.spec}); expected {spec}")
            return ds
        (root / "chunks").mkdir(parents=True, exist_ok=True)
        ds = cls(root, spec, extra)
        ds._write_metadata()
        return ds

    def _write_metadata(self) -> None:
        atomic_write_text(self.root / "metadata.json",
                          json.dumps(self.spec.to_dict() | {"extra": self.extra}, indent=1))

    def has_chunk(self, chunk_id: str) -> bool:
        return (self.root / "chunks" / chunk_id / "chunk.json").exists()

    def write_chunk(self, chunk_id: str, transitions: TensorDict, steps: TensorDict,
                    info: Mapping) -> None:
        """Write one episode's tables atomically (temp dir, then rename)."""
        final = self.root / "chunks" / chunk_id
        if final.exists():
            return
        tmp = Path(tempfile.mkdtemp(prefix=f".{chunk_id}.", dir=self.root / "chunks"))
        try:
            transitions.memmap_(tmp / "transitions")
            steps.memmap_(tmp / "steps")
            files = {str(f.relative_to(tmp)): f.stat().st_size
                     for f in sorted(tmp.rglob("*")) if f.is_file()}
            (tmp / "chunk.json").write_text(json.dumps(
                {"id": chunk_id, "transitions": int(transitions.batch_size[0]),
                 "steps": int(steps.batch_size[0]), "files": files, **info}))
            try:
                os.replace(tmp, final)
            except OSError:
                if not (final / "chunk.json").exists():
                    raise
                # Another writer finished the same chunk between our check and our rename (a
                # resumed collection racing a worker the killed run left behind): episodes are
                # deterministic, so theirs is ours; keep it, drop this copy.
                shutil.rmtree(tmp, ignore_errors=True)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    # -- reading -----------------------------------------------------------------------------
    @classmethod
    def open(cls, root: str | os.PathLike, *, scenario: str | None = None,
             spec: DatasetSpec | None = None) -> OfflineDataset:
        """Open a dataset directory; with ``scenario`` (a name) or ``spec`` (what the caller's
        env produces) a dataset recorded for something else is refused, naming the field."""
        root = Path(root)
        meta = root / "metadata.json"
        if not meta.is_file():
            raise DatasetError(f"{root} is not a dataset (no metadata.json)")
        try:
            data = json.loads(meta.read_text())
        except (ValueError, RecursionError) as err:  # JSON, UTF-8, 5000-digit numbers
            raise DatasetError(f"{meta} is corrupted: {err}") from None
        if not isinstance(data, dict):
            raise DatasetError(f"{meta} must hold a JSON object, got {type(data).__name__}")
        try:
            found = DatasetSpec.from_dict(data)
        except DatasetError as err:
            raise DatasetError(f"{meta}: {err}") from None
        extra = data.get("extra", {})
        if not isinstance(extra, dict):
            raise DatasetError(f"{meta}: metadata field 'extra' must be an object, got "
                               f"{short_repr(extra)}")
        if scenario is not None and found.scenario != scenario:
            raise DatasetError(f"{root} was recorded on scenario {found.scenario!r} (metadata "
                               f"field 'scenario'), not on {scenario!r}")
        if spec is not None and found != spec:
            diff = [f for f in ("scenario", "agents", "n_greens", "obs_dims", "delta_s",
                                "observation") if getattr(found, f) != getattr(spec, f)]
            raise DatasetError(f"{root} does not match what was asked for: metadata field(s) "
                               f"{diff} are " + ", ".join(
                                   f"{f}={getattr(found, f)!r} (expected {getattr(spec, f)!r})"
                                   for f in diff))
        return cls(root, found, extra)

    def chunk_ids(self) -> list[str]:
        d = self.root / "chunks"
        return sorted(p.name for p in d.iterdir() if not p.name.startswith(".")) if d.exists() \
            else []

    def chunk_info(self, chunk_id: str) -> dict:
        path = self.root / "chunks" / chunk_id / "chunk.json"
        try:
            info = json.loads(path.read_text())
        except (OSError, ValueError, RecursionError) as err:
            raise DatasetError(f"chunk {chunk_id!r} of {self.root}: chunk.json unreadable "
                               f"({err})") from None
        if not isinstance(info, dict):
            raise DatasetError(f"chunk {chunk_id!r} of {self.root}: chunk.json must hold an "
                               f"object, got {short_repr(info)}")
        for key in ("transitions", "steps"):
            if not is_count(info.get(key), 10**9):
                raise DatasetError(f"chunk {chunk_id!r} of {self.root}: chunk.json field {key!r} "
                                   f"must be a positive whole number, got "
                                   f"{short_repr(info.get(key))}")
        if not isinstance(info.get("files", {}), dict):
            raise DatasetError(f"chunk {chunk_id!r} of {self.root}: chunk.json field 'files' "
                               "must be an object")
        return info

    def load_chunk(self, chunk_id: str) -> tuple[TensorDict, TensorDict, dict]:
        """One chunk's transitions and steps tables (memory-mapped) and its ``chunk.json``;
        every file's size is checked against the manifest before anything is mapped."""
        path = self.root / "chunks" / chunk_id
        info = self.chunk_info(chunk_id)
        for rel, size in info.get("files", {}).items():  # before mapping anything
            f = path / rel
            if not f.is_file() or f.stat().st_size != size:
                have = f.stat().st_size if f.is_file() else "missing"
                raise DatasetError(f"chunk {chunk_id!r} of {self.root} is truncated or "
                                   f"corrupted: {rel} is {have} bytes, expected {size}")
        try:
            tr = TensorDict.load_memmap(path / "transitions")
            st = TensorDict.load_memmap(path / "steps")
        except Exception as err:
            raise DatasetError(f"chunk {chunk_id!r} of {self.root} is truncated or corrupted: "
                               f"{err}") from None
        if tr.batch_size[0] != info.get("transitions") or st.batch_size[0] != info.get("steps"):
            raise DatasetError(f"chunk {chunk_id!r} of {self.root} is truncated: sizes "
                               f"{tr.batch_size[0]}/{st.batch_size[0]} differ from chunk.json")
        n, P, D = len(self.spec.agents), self.spec.max_greens, self.spec.max_obs
        try:
            shapes_ok = tuple(tr["agents", "action"].shape[1:]) == (n, P) and \
                tr["agents", "observation"].shape[-1] == D
        except KeyError as err:
            raise DatasetError(f"chunk {chunk_id!r} of {self.root} lacks field {err}") from None
        if not shapes_ok:
            raise DatasetError(f"chunk {chunk_id!r} has shapes that do not match metadata.json")
        tr = with_switch_delays(tr)
        check_tables(self.spec, tr, st, f"chunk {chunk_id!r} of {self.root}")
        return tr, st, info

    def iter_chunks(self) -> Iterator[tuple[TensorDict, TensorDict, dict]]:
        for cid in self.chunk_ids():
            yield self.load_chunk(cid)

    def load(self) -> tuple[TensorDict, TensorDict]:
        """All transitions and steps, concatenated (trace starts re-based, episodes renumbered
        in chunk order)."""
        trs, sts, offset = [], [], 0
        for k, (tr, st, _) in enumerate(self.iter_chunks()):
            tr = tr.clone()
            tr["trace", "start"] += offset
            tr["episode"] = torch.full_like(tr["episode"], k)
            offset += st.batch_size[0]
            trs.append(tr)
            sts.append(st.clone())
        if not trs:
            raise DatasetError(f"{self.root} has no transitions")
        return torch.cat(trs), torch.cat(sts)

    def __len__(self) -> int:
        return sum(self.chunk_info(c)["transitions"] for c in self.chunk_ids())

    # -- replay buffer -----------------------------------------------------------------------
    def as_replay_buffer(self, batch_size: int, transitions: TensorDict | None = None,
                         transform=None, seed: int | None = None,
                         generator: torch.Generator | None = None,
                         storage_size: int | None = None):
        """The transitions in a TorchRL ``TensorDictReplayBuffer`` (uniform sampling).

        ``transform`` runs its inverse pass on the transitions as they are written (batch
        augmentation adds rows there) and its forward pass on every sampled batch (surrogate
        reward clipping). ``storage_size``: the rows stored after that inverse pass (default:
        as many as ``transitions`` has). ``generator`` (or a new one from ``seed``) draws the
        minibatch indices: ``torch.randint(rows, (batch_size,), generator=generator)``.
        """
        from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
        from torchrl.data.replay_buffers.samplers import RandomSampler

        data = transitions if transitions is not None else self.load()[0]
        if generator is None and seed is not None:
            generator = torch.Generator().manual_seed(seed)
        size = storage_size or data.batch_size[0]
        rb = TensorDictReplayBuffer(storage=LazyTensorStorage(size), sampler=RandomSampler(),
                                    batch_size=batch_size, transform=transform,
                                    generator=generator)
        log = logging.getLogger("torchrl")  # its storage announces every allocation at INFO
        level = log.level
        log.setLevel(max(level, logging.WARNING))
        try:
            written = rb.extend(data).shape[0]
        finally:
            log.setLevel(level)
        if written > size:  # the writer went round and overwrote rows
            raise ValueError(f"storage_size={size} holds fewer rows than the transform wrote "
                             f"({written})")
        return rb

    # -- merging and splitting ---------------------------------------------------------------
    def copy_chunks_to(self, other: OfflineDataset, chunk_ids: Sequence[str],
                       prefix: str = "") -> None:
        if other.spec != self.spec:
            raise DatasetError(f"cannot merge datasets of different specs: {self.spec} vs "
                               f"{other.spec}")
        for cid in chunk_ids:
            src = self.root / "chunks" / cid
            dst = other.root / "chunks" / f"{prefix}{cid}"
            if not dst.exists():
                tmp = Path(tempfile.mkdtemp(prefix=".copy.", dir=other.root / "chunks"))
                shutil.copytree(src, tmp, dirs_exist_ok=True)
                os.replace(tmp, dst)

    @classmethod
    def merge(cls, out: str | os.PathLike, sources: Sequence[OfflineDataset]) -> OfflineDataset:
        """A new dataset with every chunk of ``sources`` (prefixed by source number)."""
        if not sources:
            raise DatasetError("nothing to merge")
        ds = cls.create(out, sources[0].spec, {"merged_from": [str(s.root) for s in sources]})
        for i, src in enumerate(sources):
            src.copy_chunks_to(ds, src.chunk_ids(), prefix=f"m{i}-")
        return ds

    def split(self, out_a: str | os.PathLike, out_b: str | os.PathLike, fraction: float,
              seed: int = 0) -> tuple[OfflineDataset, OfflineDataset]:
        """Split by episode (chunk) into two datasets, ``fraction`` of the episodes in the first."""
        ids = self.chunk_ids()
        rng = np.random.default_rng(seed)
        perm = [ids[i] for i in rng.permutation(len(ids))]
        k = round(fraction * len(ids))
        a = OfflineDataset.create(out_a, self.spec, {"split_of": str(self.root)})
        b = OfflineDataset.create(out_b, self.spec, {"split_of": str(self.root)})
        self.copy_chunks_to(a, sorted(perm[:k]))
        self.copy_chunks_to(b, sorted(perm[k:]))
        return a, b

    def summary(self) -> dict:
        """Transitions, agents, plans and reward statistics (``tsc data info``)."""
        tr, _ = self.load()
        r_g = tr["next", "reward"].reshape(-1)
        r_l = tr["next", "agents", "reward"].squeeze(-1)
        cycles = tr["cycle_s"].reshape(-1)
        sources = {}
        for c in self.chunk_ids():
            src = self.chunk_info(c).get("source", "?")
            sources[src] = sources.get(src, 0) + 1
        return {"root": str(self.root), "scenario": self.spec.scenario,
                "agents": list(self.spec.agents), "n_greens": list(self.spec.n_greens),
                "episodes": len(self.chunk_ids()), "transitions": int(tr.batch_size[0]),
                "sources": sources,
                "cycle_s": {"min": float(cycles.min()), "max": float(cycles.max()),
                            "distinct": int(torch.unique(cycles).numel())},
                "reward_global": _stats(r_g),
                "reward_local": {a: _stats(r_l[:, i]) for i, a in enumerate(self.spec.agents)}}


def _stats(x: torch.Tensor) -> dict:
    x = x.double()
    return {"mean": float(x.mean()), "std": float(x.std()) if x.numel() > 1 else 0.0,
            "min": float(x.min()), "median": float(x.median()), "max": float(x.max())}
