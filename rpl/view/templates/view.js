// The page's glue: draws each run's plotly figures and links the tree, the timeline, the map
// and the ARPlace heat maps, so that choosing a task or an event shows it in all of them.
// window.rplView[key].select(taskId) and .selectEvent(index) do it from a script.
(function () {
  "use strict";
  var CONFIG = {responsive: true, displaylogo: false, scrollZoom: true};
  window.rplView = window.rplView || {};

  function json(root, name) {
    return JSON.parse(root.querySelector("script[data-rpl='" + name + "']").textContent);
  }

  function initRun(root) {
    var data = json(root, "data"), figures = json(root, "figures");
    var mapDiv = root.querySelector(".rpl-map"), timeDiv = root.querySelector(".rpl-timeline");
    var mapMeta = figures.map.layout.meta;
    Plotly.newPlot(mapDiv, figures.map.data, figures.map.layout, CONFIG);
    Plotly.newPlot(timeDiv, figures.timeline.data, figures.timeline.layout, CONFIG);
    root.querySelectorAll(".rpl-place").forEach(function (div) {
      var fig = figures.places[Number(div.dataset.place)];
      Plotly.newPlot(div, fig.data, fig.layout, {displaylogo: false, staticPlot: false});
    });

    function robotSegment(start, end) {
      var r = data.robot, xs = [], ys = [], before = -1;
      for (var i = 0; i < r.t.length; i++) {
        if (r.t[i] < start) { before = i; continue; }
        if (r.t[i] > end) break;
        xs.push(r.x[i]); ys.push(r.y[i]);
      }
      if (before >= 0) { xs.unshift(r.x[before]); ys.unshift(r.y[before]); }
      return [xs, ys];
    }

    function robotAt(time) {
      var r = data.robot, k = -1;
      for (var i = 0; i < r.t.length && r.t[i] <= time; i++) k = i;
      return k < 0 ? null : [r.x[k], r.y[k]];
    }

    function showPlace(k) {  // the k-th ARPlace on the map and in the gallery (null: none)
      var traces = mapMeta.places, visible = traces.map(function (_, i) { return i === k; });
      if (traces.length) Plotly.restyle(mapDiv, {visible: visible, showscale: visible}, traces);
      root.querySelectorAll(".places figure").forEach(function (f) {
        f.classList.toggle("selected", f.dataset.place === String(k));
      });
    }

    function placeOf(taskId, time) {  // the place that decided a task's location (at a time)
      var found = null;
      data.places.forEach(function (p, k) {
        if (String(p.task) === String(taskId) && (time === undefined || Math.abs(p.time - time) < 1e-9)) found = k;
      });
      return found;
    }

    function markTree(taskId, scroll) {
      root.querySelectorAll("li.task.selected").forEach(function (li) { li.classList.remove("selected"); });
      var li = root.querySelector("li.task[data-task-id='" + taskId + "']");
      if (!li) return;
      li.classList.add("selected");
      for (var up = li.parentElement; up && up !== root; up = up.parentElement) {
        if (up.classList && up.classList.contains("folded")) up.classList.remove("folded");
      }
      if (scroll) li.scrollIntoView({block: "nearest"});
    }

    function select(taskId, options) {
      var task = data.tasks[taskId];
      if (!task) return false;
      options = options || {};
      root.dataset.selectedTask = String(taskId);
      markTree(taskId, !options.fromTree);
      var seg = robotSegment(task.start, task.end);
      Plotly.restyle(mapDiv, {x: [seg[0]], y: [seg[1]]}, [mapMeta.highlight]);
      if (!options.keepEvent) Plotly.restyle(mapDiv, {x: [[]], y: [[]]}, [mapMeta.event]);
      var shapes = [{type: "rect", xref: "x", yref: "y", x0: task.start, x1: Math.max(task.end, task.start + 1e-3),
                     y0: task.row - 0.5, y1: task.row + 0.5, line: {color: "#ff7f0e", width: 2},
                     fillcolor: "rgba(255,127,14,0.15)"}];
      if (options.time !== undefined) {
        shapes.push({type: "line", xref: "x", yref: "paper", x0: options.time, x1: options.time, y0: 0, y1: 1,
                     line: {color: "#ff7f0e", width: 1, dash: "dot"}});
      }
      var range = timeDiv.layout.yaxis.range, lo = Math.min(range[0], range[1]), hi = Math.max(range[0], range[1]);
      var update = {shapes: shapes};
      if (task.row < lo || task.row > hi) {
        var half = (hi - lo) / 2;
        update["yaxis.range"] = [task.row + half, task.row - half];
      }
      Plotly.relayout(timeDiv, update);
      var place = placeOf(taskId);
      if (place !== null) showPlace(place);
      else if (!options.keepEvent) showPlace(null);
      return true;
    }

    function selectEvent(index) {
      var event = data.events.filter(function (e) { return e.index === index; })[0];
      if (!event) return false;
      root.dataset.selectedEvent = String(index);
      if (event.task !== null) select(event.task, {keepEvent: true, time: event.time});
      var where = event.where || robotAt(event.time);
      Plotly.restyle(mapDiv, {x: [where ? [where[0]] : []], y: [where ? [where[1]] : []]}, [mapMeta.event]);
      if (event.kind === "location-resolved") showPlace(placeOf(event.task, event.time));
      return true;
    }

    timeDiv.on("plotly_click", function (e) {
      var id = e.points[0].customdata;
      if (id === undefined) return;
      if (id < 0) selectEvent(-1 - id); else select(id);
    });
    mapDiv.on("plotly_click", function (e) {
      var id = e.points[0].customdata;
      if (typeof id === "number") select(id);
    });
    root.querySelector(".tree-panel").addEventListener("click", function (e) {
      var fold = e.target.closest(".fold");
      var li = e.target.closest("li.task");
      if (!li) return;
      if (fold) { li.classList.toggle("folded"); return; }
      if (e.target.closest("button.code")) { toggleCode(li); return; }
      if (e.target.closest("pre.code")) return;
      if (e.target.closest(".task-row")) select(li.dataset.taskId, {fromTree: true});
    });
    function toggleCode(li) {  // the code is put in the page's tree only when asked for
      var pre = li.querySelector(":scope > pre.code");
      if (pre) { pre.remove(); return; }
      pre = document.createElement("pre");
      pre.className = "code";
      pre.textContent = data.code[li.dataset.taskId];
      li.querySelector(":scope > .task-row").after(pre);
    }
    window.rplView[root.dataset.key] = {select: select, selectEvent: selectEvent, data: data,
                                        map: mapDiv, timeline: timeDiv, meta: mapMeta};
  }

  function start() {
    var started = performance.now();
    document.querySelectorAll(".run[data-key]").forEach(initRun);
    document.body.dataset.rendered = String(Math.round(performance.now() - started));
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
