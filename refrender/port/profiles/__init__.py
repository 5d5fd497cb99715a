"""Tolerance profiles of `refrender compare`: reviewed TOML files (exact.toml, gpu.toml here;
docs/porting.md, "Profiles", gives every bound's reason).

    profile = load_profile("gpu")          # a shipped profile by name, or a path to a TOML file
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from refrender.errors import UserError, shown, shown_path
from refrender.inputfiles import CAPS, parse_toml, read_text

# table -> key -> (type, lowest, highest); every table also takes "reason" (a string)
SCHEMA = {
    "unorm8": {"tolerance": (int, 0, 255)},
    "float32": {"ulps": (int, 0, 1 << 22)},
    "depth24": {"units": (int, 0, 1 << 24)},
    "raster": {"enabled": (bool, None, None), "subpixel_bits": (int, 0, 16),
               "reference_subpixel_bits": (int, 0, 16), "uvw_bits": (int, 0, 16), "grid": (int, 1, 4),
               "texel_radius": (int, 0, 8)},
    "verdict": {"max_failing": (int, 0, 1 << 30), "partial_per_size": (float, 0.0, 1024.0)},
    "bias": {"mean": (float, 0.0, 255.0), "values": (int, 0, 1 << 30)},
}
REQUIRED = {"raster": ("enabled",)}    # in a [raster] table; an absent table means exact comparison


@dataclass(frozen=True)
class Profile:
    name: str
    summary: str
    source: str
    unorm8: int
    ulps: int
    depth24: int
    raster: bool
    subpixel_bits: int
    reference_subpixel_bits: int
    uvw_bits: int
    grid: int
    texel_radius: int
    max_failing: int
    partial_per_size: float
    bias_mean: float
    bias_values: int
    reasons: dict

    def snap_shift(self, port_subpixel_bits=None) -> float:
        """The displacement (pixels) of the raster variants: twice the largest per-axis
        difference between two vertices snapped to the port's and to refrender's grids
        (docs/porting.md, "The envelope")."""
        bits = self.subpixel_bits if port_subpixel_bits is None else port_subpixel_bits
        return 2.0 * (2.0 ** -(bits + 1) + 2.0 ** -(self.reference_subpixel_bits + 1))

    def describe(self) -> dict:
        return {"name": self.name, "source": self.source, "summary": self.summary,
                "unorm8_tolerance": self.unorm8, "float32_ulps": self.ulps, "depth24_units": self.depth24,
                "raster": self.raster, "subpixel_bits_default": self.subpixel_bits,
                "reference_subpixel_bits": self.reference_subpixel_bits, "uvw_bits": self.uvw_bits,
                "grid": self.grid, "texel_radius": self.texel_radius, "max_failing": self.max_failing, "reasons": self.reasons}


def shipped_profiles() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(__package__).iterdir() if p.name.endswith(".toml"))


def load_profile(spec: str) -> Profile:
    """A shipped profile by name ('exact', 'gpu') or a TOML file of the same form."""
    if spec in shipped_profiles():
        source = f"refrender/port/profiles/{spec}.toml"
        text = resources.files(__package__).joinpath(f"{spec}.toml").read_text(encoding="utf-8")
    else:
        path = Path(spec)
        if not path.exists():
            raise UserError(f"--profile {shown_path(spec)}: neither a shipped profile "
                            f"({', '.join(shipped_profiles())}) nor a TOML file")
        source = shown_path(path)
        text = read_text(path, "a profile TOML file", CAPS["profile"])
    return parse_profile(text, source)


def _value(data, table, key, source):
    kind, lo, hi = SCHEMA[table][key]
    value = data[table][key]
    if kind is bool:
        if not isinstance(value, bool):
            raise UserError(f"{source}: [{table}] {key}: expected true or false, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
            raise UserError(f"{source}: [{table}] {key}: expected a number {lo} to {hi}, got {value!r}")
        return float(value)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise UserError(f"{source}: [{table}] {key}: expected an integer {lo} to {hi}, got {value!r}")
    return value


def parse_profile(text: str, source: str) -> Profile:
    """A Profile from TOML text; UserError names the table, key and what was expected."""
    data = parse_toml(text, source, "a profile (docs/porting.md, \"Profiles\")")
    for key in data:
        if key not in SCHEMA and key not in ("name", "summary"):
            raise UserError(f"{source}: unknown table or key {key!r}; expected name, summary, "
                            f"{', '.join(f'[{t}]' for t in SCHEMA)}")
    if not isinstance(data.get("name"), str) or not data["name"]:
        raise UserError(f"{source}: name: expected the profile's name as a string")
    reasons = {}
    for table, keys in SCHEMA.items():
        if table not in data:           # an absent table keeps its exact default
            data[table] = {}
            continue
        section = data[table]
        if not isinstance(section, dict):
            raise UserError(f"{source}: {table}: expected a [{table}] table")
        for key in section:
            if key not in keys and key != "reason":
                raise UserError(f"{source}: [{table}] unknown key {key!r}; expected {', '.join(keys)}, reason")
        if not isinstance(section.get("reason"), str) or not section["reason"].strip():
            raise UserError(f"{source}: [{table}] reason: every bound needs its reason (a string)")
        reasons[table] = section["reason"]
        for key in REQUIRED.get(table, ()):
            if key not in section:
                raise UserError(f"{source}: [{table}] {key}: missing")
    get = lambda table, key, default: _value(data, table, key, source) if key in data[table] else default  # noqa: E731
    raster = get("raster", "enabled", False)
    return Profile(name=data["name"], summary=str(data.get("summary", "")), source=source,
                   unorm8=get("unorm8", "tolerance", 0), ulps=get("float32", "ulps", 0),
                   depth24=get("depth24", "units", 0), raster=raster,
                   subpixel_bits=get("raster", "subpixel_bits", 4),
                   reference_subpixel_bits=get("raster", "reference_subpixel_bits", 8),
                   uvw_bits=get("raster", "uvw_bits", 6), grid=get("raster", "grid", 2),
                   texel_radius=get("raster", "texel_radius", 2), max_failing=get("verdict", "max_failing", 0),
                   partial_per_size=get("verdict", "partial_per_size", 0.0), bias_mean=get("bias", "mean", 0.0),
                   bias_values=get("bias", "values", 0),
                   reasons=reasons)
