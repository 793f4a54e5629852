/* levsim report: the interactive time series of index.html.
 *
 * Draws the run's series (series.js, written by levsim report beside this
 * file: window.LEVSIM_DATA) with uPlot (vendored beside it, MIT): linked
 * panels over time with a shared cursor and a readout of every series;
 * drag to zoom, the mouse wheel zooms about the cursor, shift + wheel pans,
 * a double click shows everything again.  The range test's repetitions are
 * a panel of their own.  For a test harness the page writes, once drawn,
 * the extents of every series it plotted (#levsim-extents, JSON), the
 * errors it met (#levsim-errors) and its drawing time (body data-draw-ms). */
(function () {
  "use strict";
  var errors = document.getElementById("levsim-errors");
  function fail(msg) {
    if (errors)
      errors.textContent += msg + "\n";
  }
  window.addEventListener("error", function (e) {
    fail("error: " + (e.message || e.type));
  });
  var start = performance.now();
  var D = window.LEVSIM_DATA;
  var root = document.getElementById("levsim-interactive");
  if (!D || !root || typeof uPlot === "undefined") {
    fail("the interactive data or uPlot did not load");
    return;
  }
  var extents = {};
  function extent(name, a) {
    var lo = Infinity, hi = -Infinity;
    for (var i = 0; i < a.length; i++) {
      var v = a[i];
      if (v === null)
        continue;
      if (v < lo)
        lo = v;
      if (v > hi)
        hi = v;
    }
    extents[name] = [lo, hi];
  }
  var COLORS = ["#1f5fb4", "#d2691e", "#2a9d3a", "#b8323a", "#7b4fa8", "#555555"];

  /* wheel zoom about the cursor, shift + wheel pans (x only) */
  function wheel(u) {
    u.over.addEventListener("wheel", function (e) {
      e.preventDefault();
      var sx = u.scales.x, lo = sx.min, hi = sx.max, w = hi - lo;
      if (!(w > 0))
        return;
      var left = u.cursor.left >= 0 ? u.cursor.left : u.over.clientWidth / 2;
      var at = u.posToVal(left, "x");
      var all0 = u.data[0][0], all1 = u.data[0][u.data[0].length - 1];
      var nlo, nhi;
      if (e.shiftKey) {
        var d = (e.deltaY > 0 ? 0.1 : -0.1) * w;
        nlo = lo + d;
        nhi = hi + d;
      } else {
        var k = e.deltaY > 0 ? 1.25 : 0.8;
        nlo = at - (at - lo) * k;
        nhi = at + (hi - at) * k;
      }
      if (nlo < all0) {
        nhi += all0 - nlo;
        nlo = all0;
      }
      if (nhi > all1) {
        nlo -= nhi - all1;
        nhi = all1;
      }
      u.setScale("x", {min: Math.max(nlo, all0), max: Math.min(nhi, all1)});
    }, {passive: false});
  }

  var plots = [];
  function panel(title, unit, names, xlabel, x, key) {
    var cols = [], series = [{label: xlabel}];
    for (var k = 0; k < names.length; k++) {
      var a = (key ? D[key] : D.series)[names[k][0]];
      if (!a)
        continue;
      cols.push(a);
      extent(names[k][0], a);
      series.push({label: names[k][1], stroke: COLORS[k % COLORS.length], width: 1.5,
                   spanGaps: false, points: {show: key === "range"}});
    }
    if (!cols.length)
      return;
    var box = document.createElement("div");
    box.className = "levsim-panel";
    box.id = "panel-" + title.toLowerCase().replace(/[^a-z0-9]+/g, "-");
    root.appendChild(box);
    var width = Math.max(400, Math.min(root.clientWidth || 960, 1400));
    var opts = {
      title: title,
      width: width,
      height: 230,
      scales: {x: {time: false}},
      axes: [{label: xlabel}, {label: unit, size: 60}],
      series: series,
      cursor: key ? {drag: {x: true, y: false}}
                  : {sync: {key: "levsim-time", setSeries: false}, drag: {x: true, y: false}},
      legend: {live: true}
    };
    var u = new uPlot(opts, [x].concat(cols), box);
    wheel(u);
    plots.push(u);
  }

  var t = D.t;
  extent("time_s", t);
  panel("Speed", "km/h", [["speed_target_kmh", "target"], ["speed_kmh", "real"]],
        "t (s)", t);
  panel("Power", "kW", [["p_wheel_kW", "wheels"], ["p_motor_elec_kW", "motor, electrical"],
                        ["p_battery_kW", "battery terminals"]], "t (s)", t);
  panel("Battery current", "A", [["current_A", "current"]], "t (s)", t);
  panel("State of charge", "%", [["soc_pct", "simulated"], ["soc_measured_pct", "measured"],
                                 ["soc_sim_trip_pct", "simulated from the log's SOC"],
                                 ["soc_regression_pct", "measured, regression"]],
        "t (s)", t);
  panel("Pack temperature", "°C", [["battery_temp_C", "pack"], ["ambient_C", "ambient"]],
        "t (s)", t);
  if (D.range && D.range.rep && D.range.rep.length)
    panel("Range test", "% SOC, Wh/km", [["soc_end_pct", "SOC at the end"],
                                         ["wh_per_km", "Wh/km"]],
          "repetition", D.range.rep, "range");

  /* a double click anywhere shows everything again */
  root.addEventListener("dblclick", function () {
    for (var i = 0; i < plots.length; i++) {
      var x = plots[i].data[0];
      plots[i].setScale("x", {min: x[0], max: x[x.length - 1]});
    }
  });
  var note = document.getElementById("levsim-decimation");
  if (note && D.shown < D.n)
    note.textContent = "Drawn from " + D.shown + " of the " + D.n + " steps: in " +
      "each of " + D.buckets + " stretches of time, the first step and every " +
      "series' lowest and highest (so no peak is lost); steps.csv has them all.";
  var ex = document.getElementById("levsim-extents");
  if (ex)
    ex.textContent = JSON.stringify(extents);
  document.body.setAttribute("data-draw-ms", (performance.now() - start).toFixed(1));
})();
