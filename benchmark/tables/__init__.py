"""Paper-table specs, published values, a score layer, and renderers: Markdown, LaTeX, curves.

from benchmark.tables import render
render("cpu")   # leaderboard/results/cpu/** -> leaderboard/tables/cpu/*.{md,tex,png}
"""

from benchmark.tables.render import paper_values, render
from benchmark.tables.scores import collect
from benchmark.tables.specs import TABLES, TableSpec

__all__ = ["TABLES", "TableSpec", "collect", "paper_values", "render"]
