/* Optional: the report is complete without JavaScript (nothing is hidden without it). This adds
   the verdict filter and the search over the rows marked data-v (filter tokens) and data-q
   (ids and titles, lower case; a check row's is its node, what and the requirements it
   verifies, read from its cells), an "expand / collapse all" button, and opens every collapsed
   section before printing. */
(function () {
  "use strict";
  var $ = function (sel) { return Array.prototype.slice.call(document.querySelectorAll(sel)); };
  var all = function () { return $("details"); };
  var b = document.getElementById("toggle-all");
  if (b) {
    b.hidden = false;
    b.addEventListener("click", function () {
      var d = all(), open = !d.every(function (x) { return x.open; });
      d.forEach(function (x) { x.open = open; });
    });
  }
  window.addEventListener("beforeprint", function () { all().forEach(function (x) { x.open = true; }); });

  var bar = document.getElementById("filters");
  if (!bar) { return; }
  var rows = $("[data-v]"), buttons = $("#filters [data-filter]");
  var texts = rows.map(function (r) {
    var q = r.getAttribute("data-q");
    if (q !== null) { return q; }
    var c = r.cells, ids = Array.prototype.map.call(c[4].querySelectorAll("a, span"), function (x) {
      return x.textContent;
    });
    return [r.getAttribute("data-key"), c[2].textContent].concat(ids).join(" ").toLowerCase();
  });
  var q = document.getElementById("filter-q"), status = document.getElementById("filter-status");
  var reset = document.getElementById("filter-reset");
  var count = function (kind) { return rows.filter(function (r) { return r.getAttribute("data-kind") === kind; }); };
  var apply = function () {
    var want = buttons.filter(function (x) { return x.getAttribute("aria-pressed") === "true"; })
      .map(function (x) { return x.getAttribute("data-filter"); });
    var text = (q.value || "").trim().toLowerCase();
    rows.forEach(function (r, i) {
      var v = r.getAttribute("data-v").split(" ");
      var ok = (!want.length || want.some(function (t) { return v.indexOf(t) >= 0; })) &&
        (!text || texts[i].indexOf(text) >= 0);
      r.hidden = !ok;
    });
    var shown = function (kind) { return count(kind).filter(function (r) { return !r.hidden; }).length; };
    status.textContent = (want.length || text)
      ? "Showing " + shown("req") + " of " + count("req").length + " requirements and " + shown("check") + " of " +
        count("check").length + " checks" + (want.length ? " (" + want.join(" or ") + ")" : "") +
        (text ? " matching \u201c" + text + "\u201d" : "") + "."
      : "Showing all " + count("req").length + " requirements and " + count("check").length + " checks.";
  };
  buttons.forEach(function (x) {
    x.addEventListener("click", function () {
      x.setAttribute("aria-pressed", x.getAttribute("aria-pressed") === "true" ? "false" : "true");
      apply();
    });
  });
  q.addEventListener("input", apply);
  reset.addEventListener("click", function () {
    buttons.forEach(function (x) { x.setAttribute("aria-pressed", "false"); });
    q.value = "";
    apply();
  });
  bar.hidden = false;
  apply();
})();
