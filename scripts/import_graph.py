# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Draw the package's import graph by layer: doc/import_graph.png (see doc/architecture.md).

    PYTHONPATH=$PWD .venv/bin/python scripts/import_graph.py [OUT.png]

The layers and the graph reader are the layering test's (test/test_layering.py), so the
picture shows what the test checks.  Each row is a layer, lowest at the bottom; an arrow
points from the importing module to the imported one (every import, also inside functions).
"""

from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

import matplotlib  # noqa: E402

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from test_layering import layer_of, LAYERS, ORDER, package_imports  # noqa: E402


def _node(module: str) -> str:
    return 'nodes.*' if module.startswith('nodes') and module != 'nodes' else module


def main(out: str = str(ROOT / 'doc' / 'import_graph.png')) -> int:
    graph = package_imports()
    edges = {(_node(a), _node(b)) for a, targets in graph.items() for b in targets
             if _node(a) != _node(b)}
    modules = sorted({_node(m) for m in graph} - {'__init__', 'nodes'})
    rows = {layer: [m for m in modules if layer_of(m.replace('.*', '.rig')) == layer]
            for layer in ORDER}
    pos = {}
    for y, layer in enumerate(ORDER):
        names = rows[layer]
        for i, name in enumerate(names):
            pos[name] = ((i + 0.5) / max(len(names), 1), y)
    fig, ax = plt.subplots(figsize=(12, 7))
    for a, b in sorted(edges):
        if a in pos and b in pos:
            (x0, y0), (x1, y1) = pos[a], pos[b]
            ax.annotate('', xy=(x1, y1 + 0.12), xytext=(x0, y0 - 0.12),
                        arrowprops={'arrowstyle': '->', 'color': '0.55', 'lw': 0.7,
                                    'shrinkA': 2, 'shrinkB': 2})
    for name, (x, y) in pos.items():
        ax.text(x, y, name, ha='center', va='center', fontsize=9,
                bbox={'boxstyle': 'round', 'fc': 'white', 'ec': '0.3'})
    for y, layer in enumerate(ORDER):
        ax.text(-0.04, y, layer, ha='right', va='center', fontsize=10, weight='bold')
    ax.set_xlim(-0.18, 1.02)
    ax.set_ylim(-0.5, len(LAYERS) - 0.5)
    ax.axis('off')
    ax.set_title('bladerotor_ros imports (arrow: imports); no arrow points up, no cycle')
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f'wrote {out}: {len(modules)} modules, {len(edges)} imports')
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:]))
