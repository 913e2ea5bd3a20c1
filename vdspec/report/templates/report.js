/* Optional: the report is complete without JavaScript. This only adds an
   "expand / collapse all" button and opens every section before printing. */
(function () {
  var all = function () { return Array.prototype.slice.call(document.querySelectorAll("details")); };
  var b = document.getElementById("toggle-all");
  if (b) {
    b.hidden = false;
    b.addEventListener("click", function () {
      var d = all(), open = !d.every(function (x) { return x.open; });
      d.forEach(function (x) { x.open = open; });
    });
  }
  window.addEventListener("beforeprint", function () { all().forEach(function (x) { x.open = true; }); });
})();
