import numpy as np
import pytest

from bonepose.exceptions import InputError
from bonepose.io import MarkerTrial, load_markermap, read_trc, write_trc
from conftest import RESOURCES
from helpers import MAPS

WALK = RESOURCES / "opensim_subject01" / "subject01_walk1.trc"


def test_reads_subject01_walk():
    t = read_trc(WALK)
    assert t.rate_hz == 60.0
    assert t.positions.shape == (151, 41, 3)
    assert t.labels[:3] == ("R.ASIS", "L.ASIS", "V.Sacral")
    assert t.meta["units"] == "mm"
    # first frame, R.ASIS, converted from mm to m
    np.testing.assert_allclose(t.positions[0, 0], [0.61724762, 1.05527502, 0.17078198], atol=1e-12)
    np.testing.assert_allclose(t.time_s[-1], 150 / 60.0)


def test_trc_round_trip_with_gaps(tmp_path, rng):
    pos = rng.normal(size=(12, 4, 3))
    pos[3:5, 2] = np.nan
    t = MarkerTrial(("A", "B", "C", "D"), pos, 100.0, np.arange(12) / 100.0)
    write_trc(tmp_path / "x.trc", t, units="m")
    back = read_trc(tmp_path / "x.trc")
    assert back.labels == t.labels
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(pos))
    np.testing.assert_allclose(back.positions, pos, atol=1e-15, equal_nan=True)


def _lines():
    return WALK.read_text().splitlines()


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda L: L[:60], "rows (truncated?)"),
        (lambda L: ["Nope"] + L[1:], "line 1: expected 'PathFileType"),
        (
            lambda L: L[:2] + [L[2].replace("mm", "furlongs")] + L[3:],
            "Units: expected one of mm, cm, m, found 'furlongs'",
        ),
        (lambda L: L[:10] + [L[10].replace("\t", "\tabc\t", 3)] + L[11:], "line 11"),
        (lambda L: L[:3] + [L[3].replace("L.ASIS", "R.ASIS")] + L[4:], "duplicated marker labels: R.ASIS"),
    ],
)
def test_bad_trc_is_named(tmp_path, edit, message):
    p = tmp_path / "bad.trc"
    p.write_text("\n".join(edit(_lines())) + "\n")
    with pytest.raises(InputError) as e:
        read_trc(p)
    assert str(p) in str(e.value) and message in str(e.value)


def test_markermaps_shipped_are_valid():
    for p in MAPS.glob("*.yaml"):
        mm = load_markermap(p)
        assert "right" in mm.sides


def test_markermap_fast_yaml_reads_what_the_strict_reader_reads():
    """libyaml's loader, where it is installed, gives every shipped map as the strict Python loader gives it, and hands
    what it would refuse (a duplicate key, an alias, a syntax error, a Python tag) to the strict loader, whose error is reported."""
    import yaml

    from bonepose.io.markermap import load_yaml

    for p in MAPS.glob("*.yaml"):
        text = p.read_text(encoding="utf-8")
        assert load_yaml(text) == load_yaml(text, fast=False)
    for bad, message in (
        ("a: 1\nb: 2\na: 3\n", "the key 'a' is given twice"),
        ("a: &x [1]\nb: *x\n", "an alias (*name) is not allowed"),
        ("a: [1\n", "while parsing a flow sequence"),
        ("a: !!python/name:os.system\n", "could not determine a constructor"),
    ):
        with pytest.raises(yaml.YAMLError) as e:
            load_yaml(bad)
        assert message in str(e.value), bad


def test_bad_markermap_names_the_key(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text(
        "pelvis: {cluster: [A, B, C], landmarks: {asis_r: A, asis_l: B}}\nright: {thigh: {cluster: [D]}, shank: {cluster: [E]}}\n"
    )
    with pytest.raises(InputError, match=r"m.yaml: pelvis.landmarks: expected 'sacrum' or both"):
        load_markermap(p)


@pytest.mark.parametrize("variant", ["gaps", "trailing tab", "spaces", "blank lines"])
def test_small_and_large_trc_readers_agree(tmp_path, rng, monkeypatch, variant):
    """The one-go reader of small files (pyarrow) reads what the block reader of large ones (pandas) reads, gaps as NaN."""
    import bonepose.io.trc as trc

    pos = rng.normal(size=(40, 4, 3))
    pos[3:9, 1] = np.nan
    write_trc(tmp_path / "a.trc", MarkerTrial(("A", "B", "C", "D"), pos, 100.0, np.arange(40) / 100.0))
    lines = (tmp_path / "a.trc").read_text().splitlines()
    head, rows = lines[:6], lines[6:]
    if variant == "trailing tab":
        rows = [r + "\t" for r in rows]
    elif variant == "spaces":
        rows = ["\t".join(" " + c if c else c for c in r.split("\t")) for r in rows]
    elif variant == "blank lines":
        rows = [x for r in rows for x in (r, "")]
    (tmp_path / "a.trc").write_text("\n".join(head + rows) + "\n")
    fast = read_trc(tmp_path / "a.trc")
    monkeypatch.setattr(trc, "FAST_PARSE_BYTES", -1)
    slow = read_trc(tmp_path / "a.trc")
    np.testing.assert_array_equal(fast.positions, slow.positions)
    np.testing.assert_array_equal(fast.time_s, slow.time_s)
    np.testing.assert_allclose(fast.positions, pos, atol=1e-12)


def _csv_reference(columns: dict) -> str:
    """The documented CSV of write_csv, by the csv module: floats as their shortest repr, NaN empty, booleans true/false."""
    import csv
    import io

    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else repr(float(v))
        if isinstance(v, (bool, np.bool_)):
            return "true" if v else "false"
        return str(v)

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(columns))
    w.writerows(zip(*([cell(v) for v in col] for col in columns.values()), strict=True))
    return buf.getvalue()


@pytest.mark.parametrize(
    "columns",
    [
        {
            "x": np.array([0.1, np.nan, -0.0, 1e-5, 1e16, np.inf, -np.inf, 5e-324]),
            "i": np.arange(8),
            "s": ["hip"] * 4 + ["knee"] * 4,
        },
        {
            "frame": list(range(5)),
            "v": [1.5, float("nan"), 2.0, -3.25, 1e300],
            "flag": [True, False, True, np.True_, False],
        },
        {"mixed": [np.float64(0.5), 1, "a", None, np.int64(3)], "u": np.array([1, 2, 3, 4, 5], dtype=np.uint8)},
        {"empty": ["", "", ""], "also": ["", "x", ""]},
        {"quoted": ["a,b", 'say "hi"', "two\nlines"], "n": [1, 2, 3]},
        {"only": ["", "a", ""]},
        {"a": [], "b": np.zeros(0)},
        {"head,er": [1, 2], "b": [3, 4]},
        {},
        {"t": np.linspace(0.0, 1.0, 70_001), "label": ["a"] * 70_000 + ["b,c"], "k": np.arange(70_001)},
    ],
    ids=[
        "floats-ints-strings",
        "lists",
        "mixed-types",
        "empty-cells",
        "quoting",
        "one-column",
        "no-rows",
        "quoted-header",
        "no-columns",
        "blocks",
    ],
)
def test_write_csv_is_the_csv_modules_bytes(tmp_path, columns):
    """write_csv's direct join writes the bytes the csv module writes (and falls back to it where a cell needs quoting),
    block by block (the last case: a block joined directly, then one that needs quoting)."""
    from bonepose.io.tables import CSV_BLOCK_ROWS, read_csv, write_csv

    assert CSV_BLOCK_ROWS < 70_000
    write_csv(tmp_path / "t.csv", columns)
    assert (tmp_path / "t.csv").read_bytes().decode("utf-8") == _csv_reference(columns)
    back = read_csv(tmp_path / "t.csv")
    assert list(back) == list(columns) and all(len(v) == len(columns[k]) for k, v in back.items())
