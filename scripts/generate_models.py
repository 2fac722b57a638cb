"""Write the bundled arms' URDFs (models/*.urdf) from their parameter tables (models/*.toml).

    python scripts/generate_models.py            # every table in models/
    python scripts/generate_models.py --check    # exit 1 if a URDF is not what its table gives
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from pinflex.model.description import ArmParameters, write_urdf

MODELS = Path(__file__).resolve().parent.parent / "models"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare instead of writing; exit 1 on any difference")
    args = parser.parse_args()
    stale = []
    for table in sorted(MODELS.glob("*.toml")):
        target = table.with_suffix(".urdf")
        params = ArmParameters.from_toml(table)
        if args.check:
            with tempfile.TemporaryDirectory() as tmp:
                fresh = write_urdf(params, Path(tmp) / target.name).read_text()
            if not target.is_file() or target.read_text() != fresh:
                stale.append(target.name)
        else:
            write_urdf(params, target)
            print(f"wrote {target.relative_to(MODELS.parent)}")
    if stale:
        print("out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
