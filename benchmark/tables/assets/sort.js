"use strict";
// Sortable tables: click (or Enter on) a header with data-sort to sort by that column.
// Numeric columns sort by each cell's data-value; cells without one (not run) stay last.
(function () {
  function key(cell, kind) {
    if (kind === "number") {
      const v = parseFloat(cell.dataset.value);
      return Number.isNaN(v) ? null : v;
    }
    return cell.textContent.trim().toLowerCase();
  }
  function sortBy(table, th, col) {
    const kind = th.dataset.sort;
    const current = th.getAttribute("aria-sort");
    const first = kind === "number" ? "descending" : "ascending";
    const dir = current === null ? first : (current === "ascending" ? "descending" : "ascending");
    for (const other of table.tHead.rows[0].cells) other.removeAttribute("aria-sort");
    th.setAttribute("aria-sort", dir);
    const sign = dir === "ascending" ? 1 : -1;
    const body = table.tBodies[0];
    const rows = Array.from(body.rows).map((row, i) => ({ row, i, k: key(row.cells[col], kind) }));
    rows.sort((a, b) => {
      if (a.k === null || b.k === null) return (a.k === null) - (b.k === null) || a.i - b.i;
      if (a.k < b.k) return -sign;
      if (a.k > b.k) return sign;
      return a.i - b.i;
    });
    for (const r of rows) body.appendChild(r.row);
  }
  for (const table of document.querySelectorAll("table.sortable")) {
    Array.from(table.tHead.rows[0].cells).forEach((th, col) => {
      if (!th.hasAttribute("data-sort")) return;
      th.tabIndex = 0;
      const go = () => sortBy(table, th, col);
      th.addEventListener("click", go);
      th.addEventListener("keydown", (e) => {
        if (e.key === "Enter" || e.key === " ") { e.preventDefault(); go(); }
      });
    });
  }
})();
