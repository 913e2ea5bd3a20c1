/* Optional: the report is complete without JavaScript (nothing is hidden without it). This adds
   the verdict filter and the search over the rows marked data-v (filter tokens): the summary's
   requirements (searched by id, title and the nodes of their tests, read from the trace), the
   check index rows (node, what and the requirements verified, read from their cells) and the
   trace's test rows (their check's text, event and requirement), an "expand / collapse all"
   button, and opens every collapsed section before printing. */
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
  var words = function (el, sel) {
    return Array.prototype.map.call(el.querySelectorAll(sel), function (x) { return x.textContent; }).join(" ");
  };
  // the trace: a test row is found by its check's text and its event's and requirement's ids and
  // titles; a heading row (event, requirement) shows while a row under it shows
  var heads = [], trace = [], traceCtx = [], reqChecks = {}, ev = null, rq = null, evText = "", rqText = "", rid = "";
  $("table.trace tr").forEach(function (r) {
    if (r.classList.contains("tev")) {
      ev = r; rq = null; rid = ""; evText = words(r, ".rid, .rtitle"); rqText = "";
      heads.push(r);
    } else if (r.classList.contains("trq")) {
      rq = r; rid = words(r, ".rid"); rqText = words(r, ".rid, .rtitle");
      heads.push(r);
    } else if (r.hasAttribute("data-v")) {
      var n = words(r, "code.node");
      trace.push({ row: r, heads: rq ? [ev, rq] : [ev], node: n || r.getAttribute("data-key") });
      traceCtx.push(evText + " " + rqText);
      if (n && rid) { (reqChecks[rid] = reqChecks[rid] || []).push(n); }
    }
  });
  var rows = $("[data-v]:not([data-kind=trace])"), checkText = {};
  var texts = rows.map(function (r) {
    var key = r.getAttribute("data-key"), c = r.cells;
    if (r.getAttribute("data-kind") === "req") {
      return [key, words(r, ".rtitle")].concat(reqChecks[key] || []).join(" ").toLowerCase();
    }
    key = words(r, "code.node");
    checkText[key] = [key, c[2].textContent, words(c[4], "a, span")].join(" ");
    return checkText[key].toLowerCase();
  });
  trace.forEach(function (t, i) {
    rows.push(t.row);
    texts.push(((checkText[t.node] || t.node) + " " + traceCtx[i]).toLowerCase());
  });
  var buttons = $("#filters [data-filter]");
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
    heads.forEach(function (h) { h.hidden = true; });
    trace.forEach(function (t) { if (!t.row.hidden) { t.heads.forEach(function (h) { h.hidden = false; }); } });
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
