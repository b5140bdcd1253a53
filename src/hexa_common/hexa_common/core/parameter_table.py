"""Print the parameters of a node as a Markdown table, from the dataclasses that define them.

    python -m hexa_common.core.parameter_table hexa_common.core.vehicle:VehicleParameters ...

The docs embed this output, and a test checks that they still match it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from hexa_common.core.parameter_spec import parameter_fields, range_text


def markdown_table(classes: Sequence[type]) -> str:
    rows = ['| name | default | range / choices | read-only | meaning |', '|---|---|---|---|---|']
    for cls in classes:
        defaults = cls()
        for f in parameter_fields(cls):
            meta = f.metadata
            value = getattr(defaults, f.name)
            default = '[' + ', '.join(f'{v:.6g}' if isinstance(v, float) else str(v) for v in value) + ']' \
                if isinstance(value, tuple) else (f"'{value}'" if isinstance(value, str) else str(value))
            if meta['choices']:
                bounds = ', '.join(meta['choices'])
            elif meta['minimum'] is not None or meta['maximum'] is not None:
                bounds = range_text(meta)
            else:
                bounds = ''
            rows.append(f'| `{f.name}` | {default} | {bounds} | {"yes" if meta["read_only"] else ""} | '
                        f'{meta["description"]} |')
    return '\n'.join(rows)


def load(spec: str) -> type:
    module, _, name = spec.partition(':')
    return getattr(importlib.import_module(module), name)


def main(argv: Sequence[str] | None = None) -> int:
    specs = list(argv if argv is not None else sys.argv[1:])
    print(markdown_table([load(spec) for spec in specs]))
    return 0


if __name__ == '__main__':
    sys.exit(main())
