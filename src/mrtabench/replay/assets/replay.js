/* mrtabench trial replay viewer: reads the embedded trace (header + event rows) and
 * reconstructs the trial at any simulated time. Same conventions as
 * mrtabench/replay/timeline.py: a move takes effect at its event (counters, target
 * states, logical cell); the drawn robot glides over the following motion interval.
 * Event rows: [t, kind, robot, ...] with the fields of EVENT_FIELDS in tracer.py. */
(function () {
  'use strict';
  var DATA = JSON.parse(document.getElementById('trace-data').textContent);
  var H = DATA.header, EV = DATA.events, REC = H.record || {};
  var N = H.n_robots, G = H.grid_size, TARGETS = H.targets, M = TARGETS.length;
  // dynamic / heterogeneous trials (docs/dynamic_hetero.md): absent in static homogeneous traces
  var RELEASE = H.release_s || null, TTAGS = H.target_tags || null, SPEEDS = H.speeds || null,
      RTAGS = H.robot_tags || null;
  var END = H.end_s !== undefined ? H.end_s : (EV.length ? EV[EV.length - 1][0] : 0);
  var SLIDER_MAX = Math.max(1, Math.ceil(END * 1000));
  var FLASH_S = 0.6, BURST_S = 0.9, TURN_S = 0.3, MOTION_S = 1.6, MAX_MOTION_S = 1.7;
  var PALETTE = ['#2f6fde', '#e4572e', '#17a398', '#9b5de5', '#f2a541', '#d1495b', '#3a86ff',
                 '#6a994e', '#c44536', '#7b6d8d', '#00a6a6', '#bc6c25'];
  var CAT_COLOR = { state: '#2f6fde', alloc: '#8e44ad', intent: '#9aa3af' };
  var OWN = { pose: 1, move: 1, call: 1, path: 1, coll: 1, quar: 1, stall: 1, pub: 1 };
  function color(r) { return PALETTE[r % PALETTE.length]; }
  function key(c) { return c[0] + ',' + c[1]; }
  function cellText(c) { return c ? '(' + c[0] + ',' + c[1] + ')' : '-'; }

  // ---- index the trace ------------------------------------------------------------------
  var times = new Float64Array(EV.length);
  var targetIndex = {};
  TARGETS.forEach(function (c, k) { targetIndex[key(c)] = k; });
  var COLS = ['duplicate_visits', 'm_state', 'm_intent', 'm_alloc', 'copies_delivered',
              'copies_dropped', 'alloc_calls', 'collision_preventions', 'quarantines',
              'stall_recoveries'];
  var NCOL = 2 * N + COLS.length, col = {};
  COLS.forEach(function (name, i) { col[name] = 2 * N + i; });
  var cumulative = new Int32Array((EV.length + 1) * NCOL);
  var frames = [], plans = [], bursts = [], pubs = [], quars = [], marks = [];
  var targetFirst = new Array(M).fill(null), targetDups = [];
  for (var k = 0; k < M; k++) targetDups.push([]);
  var lastOwn = [], pending = [];
  for (var r = 0; r < N; r++) {
    frames.push([[0, H.starts[r], H.headings[r], 0]]);
    plans.push([[0, null, [], []]]);
    lastOwn.push(-1); pending.push(-1);
  }
  var SIMPLE = { call: 'alloc_calls', coll: 'collision_preventions', quar: 'quarantines', stall: 'stall_recoveries' };
  EV.forEach(function (e, i) {
    var t = e[0], kind = e[1], rb = e[2], base = (i + 1) * NCOL, prev = i * NCOL;
    times[i] = t;
    for (var c = 0; c < NCOL; c++) cumulative[base + c] = cumulative[prev + c];
    if (rb < 0) return;  // a world event (target release): no robot state
    if (OWN[kind] && t > lastOwn[rb]) {
      if (pending[rb] >= 0) {
        var f = frames[rb][pending[rb]];
        f[3] = Math.min(t - f[0], MAX_MOTION_S);
        pending[rb] = -1;
      }
      lastOwn[rb] = t;
    }
    var pl = plans[rb], last = pl[pl.length - 1];
    if (kind === 'move') {
      var cell = [e[3], e[4]], tk = targetIndex[key(cell)];
      cumulative[base + rb] += 1;
      frames[rb].push([t, cell, e[5], MOTION_S]);
      pending[rb] = frames[rb].length - 1;
      if (last[3].length && last[3][0][0] === cell[0] && last[3][0][1] === cell[1])
        pl.push([t, last[1], last[2], last[3].slice(1)]);
      if (e[6]) {
        cumulative[base + N + rb] += 1; targetFirst[tk] = [t, rb];
        bursts.push([t, 'first', cell, rb]); marks.push([t, 'first']);
      } else if (e[7]) {
        cumulative[base + col.duplicate_visits] += 1; targetDups[tk].push(t);
        bursts.push([t, 'dup', cell, rb]); marks.push([t, 'dup']);
      }
    } else if (kind === 'pose') {
      frames[rb].push([t, [e[3], e[4]], e[5], TURN_S]);
    } else if (kind === 'call') {
      pl.push([t, e[3], e[4], []]);
    } else if (kind === 'path') {
      pl.push([t, e[3], last[2], e[4]]);
    } else if (kind === 'clear') {
      pl.push([t, null, [], []]);
    } else if (kind === 'pub') {
      cumulative[base + col['m_' + e[4]]] += 1;
      if (e[4] !== 'intent') cumulative[base + col.copies_dropped] += e[7].length;
      pubs.push(e);
    } else if (kind === 'recv') {
      if (e[4] !== 'intent') cumulative[base + col.copies_delivered] += 1;
    }
    if (SIMPLE[kind]) {
      cumulative[base + col[SIMPLE[kind]]] += 1;
      if (kind === 'coll') { bursts.push([t, 'coll', [e[3], e[4]], rb]); marks.push([t, 'coll']); }
      if (kind === 'quar') { quars.push([t, e[5], rb, e[3], e[4]]); marks.push([t, 'quar']); }
    }
  });
  var pubTimes = pubs.map(function (p) { return p[0]; });
  var frameTimes = frames.map(function (fs) { return fs.map(function (f) { return f[0]; }); });
  var planTimes = plans.map(function (ps) { return ps.map(function (p) { return p[0]; }); });

  function bisectRight(arr, x) {
    var lo = 0, hi = arr.length;
    while (lo < hi) { var mid = (lo + hi) >> 1; if (arr[mid] <= x) lo = mid + 1; else hi = mid; }
    return lo;
  }
  function bisectLeft(arr, x) {
    var lo = 0, hi = arr.length;
    while (lo < hi) { var mid = (lo + hi) >> 1; if (arr[mid] < x) lo = mid + 1; else hi = mid; }
    return lo;
  }
  function gini(values) {
    var xs = values.slice().sort(function (a, b) { return a - b; }), n = xs.length, total = 0, w = 0;
    xs.forEach(function (x, i) { total += x; w += (i + 1) * x; });
    return (n === 0 || total === 0) ? 0 : 2 * w / (n * total) - (n + 1) / n;
  }

  // ---- state at time t -------------------------------------------------------------------
  function countersAt(t) {
    var idx = bisectRight(times, t), base = idx * NCOL, steps = [], firsts = [];
    for (var r = 0; r < N; r++) { steps.push(cumulative[base + r]); firsts.push(cumulative[base + N + r]); }
    var c = {};
    COLS.forEach(function (name) { c[name] = cumulative[base + col[name]]; });
    c.s_sum = steps.reduce(function (a, b) { return a + b; }, 0);
    c.s_max = Math.max.apply(null, steps);
    c.completions = firsts.reduce(function (a, b) { return a + b; }, 0);
    c.m_sum = c.m_state + c.m_intent + c.m_alloc;
    c.completion_gini = gini(firsts);
    c.steps = steps; c.firsts = firsts; c.eventIndex = idx;
    return c;
  }
  function robotAt(r, t) {
    var fs = frames[r], k = Math.max(bisectRight(frameTimes[r], t) - 1, 0), f = fs[k];
    var prev = k ? fs[k - 1] : f, dur = f[3];
    var a = dur <= 0 ? 1 : Math.min(Math.max((t - f[0]) / dur, 0), 1);
    var turn = ((f[2] - prev[2] + 2) % 4 + 4) % 4 - 2;
    var trail = [];
    for (var i = 0; i <= k; i++) {
      var c = fs[i][1], lt = trail[trail.length - 1];
      if (!lt || lt[0] !== c[0] || lt[1] !== c[1]) trail.push(c);
    }
    var p = plans[r][bisectRight(planTimes[r], t) - 1];
    return { x: prev[1][0] + (f[1][0] - prev[1][0]) * a, y: prev[1][1] + (f[1][1] - prev[1][1]) * a,
             heading: prev[2] + turn * a, cell: f[1], trail: trail, goal: p[1], route: p[2], path: p[3] };
  }

  // ---- drawing ----------------------------------------------------------------------------
  var canvas = document.getElementById('grid'), ctx = canvas.getContext('2d');
  var layers = { trails: true, paths: true, routes: true, messages: true, intents: false };
  var view = { size: 600, pad: 26, cell: 30 };
  function resize() {
    var stage = document.getElementById('stage');
    var size = Math.max(280, Math.min(stage.clientWidth - 16, stage.clientHeight - 16));
    var dpr = window.devicePixelRatio || 1;
    canvas.style.width = size + 'px'; canvas.style.height = size + 'px';
    canvas.width = Math.round(size * dpr); canvas.height = Math.round(size * dpr);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    view.size = size; view.cell = (size - 2 * view.pad) / G;
  }
  function px(x) { return view.pad + (x + 0.5) * view.cell; }
  function py(y) { return view.size - view.pad - (y + 0.5) * view.cell; }
  function alpha(hex, a) {
    var n = parseInt(hex.slice(1), 16);
    return 'rgba(' + (n >> 16) + ',' + ((n >> 8) & 255) + ',' + (n & 255) + ',' + a + ')';
  }

  function drawGrid() {
    var s = view.cell, p = view.pad;
    ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, view.size, view.size);
    ctx.strokeStyle = '#e6e9ef'; ctx.lineWidth = 1; ctx.beginPath();
    for (var i = 0; i <= G; i++) {
      ctx.moveTo(p + i * s, p); ctx.lineTo(p + i * s, p + G * s);
      ctx.moveTo(p, p + i * s); ctx.lineTo(p + G * s, p + i * s);
    }
    ctx.stroke();
    ctx.strokeStyle = '#c5cad3'; ctx.strokeRect(p, p, G * s, G * s);
    ctx.fillStyle = '#9aa3af'; ctx.font = '10px system-ui, sans-serif'; ctx.textAlign = 'center';
    var every = G > 24 ? 5 : (G > 12 ? 3 : 1);
    for (var v = 0; v < G; v += every) {
      ctx.fillText(String(v), px(v), view.size - p + 13);
      ctx.textAlign = 'right'; ctx.fillText(String(v), p - 5, py(v) + 3); ctx.textAlign = 'center';
    }
  }
  function drawQuarantines(t) {
    quars.forEach(function (q) {
      if (q[0] > t || t >= q[1]) return;
      var x = px(q[3]), y = py(q[4]), h = view.cell * 0.48;
      ctx.save(); ctx.strokeStyle = alpha(color(q[2]), 0.8); ctx.lineWidth = 1.5;
      ctx.setLineDash([3, 3]); ctx.strokeRect(x - h, y - h, 2 * h, 2 * h); ctx.restore();
    });
  }
  function drawTrails(states) {
    if (!layers.trails) return;
    states.forEach(function (s, r) {
      if (s.trail.length < 1) return;
      ctx.strokeStyle = alpha(color(r), 0.28); ctx.lineWidth = Math.max(3, view.cell * 0.22);
      ctx.lineCap = 'round'; ctx.lineJoin = 'round'; ctx.beginPath();
      ctx.moveTo(px(s.trail[0][0]), py(s.trail[0][1]));
      for (var i = 1; i < s.trail.length - 1; i++) ctx.lineTo(px(s.trail[i][0]), py(s.trail[i][1]));
      ctx.lineTo(px(s.x), py(s.y)); ctx.stroke();
    });
  }
  function drawPlans(states) {
    states.forEach(function (s, r) {
      var c = color(r);
      if (layers.routes && s.route.length) {
        ctx.save(); ctx.strokeStyle = alpha(c, 0.55); ctx.lineWidth = 1.3; ctx.setLineDash([2, 4]);
        ctx.beginPath(); ctx.moveTo(px(s.x), py(s.y));
        s.route.forEach(function (q) { ctx.lineTo(px(q[0]), py(q[1])); }); ctx.stroke(); ctx.restore();
        s.route.forEach(function (q, i) {
          var x = px(q[0]) + view.cell * 0.3, y = py(q[1]) - view.cell * 0.3;
          ctx.fillStyle = c; ctx.beginPath(); ctx.arc(x, y, Math.max(5, view.cell * 0.17), 0, 2 * Math.PI); ctx.fill();
          ctx.fillStyle = '#fff'; ctx.font = 'bold ' + Math.max(8, Math.round(view.cell * 0.22)) + 'px system-ui, sans-serif';
          ctx.textAlign = 'center'; ctx.textBaseline = 'middle'; ctx.fillText(String(i + 1), x, y + 0.5);
          ctx.textBaseline = 'alphabetic';
        });
      }
      if (layers.paths && s.path.length) {
        ctx.strokeStyle = alpha(c, 0.75); ctx.lineWidth = 2.2; ctx.lineJoin = 'round'; ctx.beginPath();
        ctx.moveTo(px(s.x), py(s.y));
        s.path.forEach(function (q) { ctx.lineTo(px(q[0]), py(q[1])); }); ctx.stroke();
      }
      if (s.goal) {
        var gx = px(s.goal[0]), gy = py(s.goal[1]), rr = view.cell * 0.44;
        ctx.strokeStyle = c; ctx.lineWidth = 2; ctx.beginPath(); ctx.arc(gx, gy, rr, 0, 2 * Math.PI); ctx.stroke();
        ctx.beginPath(); ctx.moveTo(gx - rr - 3, gy); ctx.lineTo(gx - rr + 4, gy); ctx.moveTo(gx + rr - 4, gy);
        ctx.lineTo(gx + rr + 3, gy); ctx.moveTo(gx, gy - rr - 3); ctx.lineTo(gx, gy - rr + 4);
        ctx.moveTo(gx, gy + rr - 4); ctx.lineTo(gx, gy + rr + 3); ctx.stroke();
      }
    });
  }
  function drawTargets(t) {
    var h = view.cell * 0.3;
    TARGETS.forEach(function (c, k) {
      var x = px(c[0]), y = py(c[1]), first = targetFirst[k];
      var done = first && first[0] <= t, dups = bisectRight(targetDups[k], t);
      if (RELEASE && RELEASE[k] > t) return;  // not yet released: unknown to everyone
      if (TTAGS && TTAGS[k]) {
        ctx.fillStyle = '#5a3e00'; ctx.font = 'bold ' + Math.max(8, Math.round(view.cell * 0.26)) + 'px system-ui, sans-serif';
        ctx.textAlign = 'left'; ctx.textBaseline = 'top'; ctx.fillText(TTAGS[k], x + h * 1.1, y + h * 0.6);
        ctx.textBaseline = 'alphabetic';
      }
      if (!done) {
        ctx.fillStyle = '#ffd166'; ctx.strokeStyle = '#b7791f'; ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.moveTo(x, y - h * 1.2); ctx.lineTo(x + h * 1.2, y); ctx.lineTo(x, y + h * 1.2);
        ctx.lineTo(x - h * 1.2, y); ctx.closePath(); ctx.fill(); ctx.stroke();
        return;
      }
      ctx.fillStyle = alpha(color(first[1]), 0.22); ctx.strokeStyle = color(first[1]); ctx.lineWidth = 1.5;
      ctx.fillRect(x - h, y - h, 2 * h, 2 * h); ctx.strokeRect(x - h, y - h, 2 * h, 2 * h);
      ctx.strokeStyle = '#1f9d55'; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(x - h * 0.55, y); ctx.lineTo(x - h * 0.1, y + h * 0.5); ctx.lineTo(x + h * 0.6, y - h * 0.5); ctx.stroke();
      if (dups) {
        ctx.strokeStyle = '#d64545'; ctx.lineWidth = 2; ctx.strokeRect(x - h - 3, y - h - 3, 2 * h + 6, 2 * h + 6);
        var bx = x + h + 2, by = y - h - 2;
        ctx.fillStyle = '#d64545'; ctx.beginPath(); ctx.arc(bx, by, Math.max(7, view.cell * 0.25), 0, 2 * Math.PI); ctx.fill();
        ctx.fillStyle = '#fff'; ctx.font = 'bold ' + Math.max(9, Math.round(view.cell * 0.28)) + 'px system-ui, sans-serif';
        ctx.textAlign = 'center'; ctx.textBaseline = 'middle'; ctx.fillText('\u00d7' + dups, bx, by + 0.5);
        ctx.textBaseline = 'alphabetic';
      }
    });
  }
  function drawMessages(t, states) {
    if (!layers.messages) return;
    var lo = bisectLeft(pubTimes, t - FLASH_S), hi = bisectRight(pubTimes, t);
    for (var i = lo; i < hi; i++) {
      var p = pubs[i], cat = p[4];
      if (cat === 'intent' && !layers.intents) continue;
      var a = 1 - (t - p[0]) / FLASH_S, s = states[p[2]], sx = px(s.x), sy = py(s.y), base = CAT_COLOR[cat];
      ctx.strokeStyle = alpha(base, 0.5 * a); ctx.lineWidth = 1.5; ctx.beginPath();
      ctx.arc(sx, sy, view.cell * (0.5 + 0.9 * (1 - a)), 0, 2 * Math.PI); ctx.stroke();
      p[6].forEach(function (rc) {
        var q = states[rc];
        ctx.strokeStyle = alpha(base, 0.75 * a); ctx.lineWidth = cat === 'intent' ? 1 : 1.8; ctx.setLineDash([]);
        ctx.beginPath(); ctx.moveTo(sx, sy); ctx.lineTo(px(q.x), py(q.y)); ctx.stroke();
      });
      p[7].forEach(function (rc) {
        var q = states[rc], qx = px(q.x), qy = py(q.y), mx = sx + (qx - sx) * 0.8, my = sy + (qy - sy) * 0.8;
        ctx.save(); ctx.strokeStyle = alpha('#d64545', 0.85 * a); ctx.lineWidth = 1.6; ctx.setLineDash([4, 4]);
        ctx.beginPath(); ctx.moveTo(sx, sy); ctx.lineTo(mx, my); ctx.stroke(); ctx.restore();
        var d = 4.5; ctx.strokeStyle = alpha('#d64545', a); ctx.lineWidth = 2.2; ctx.beginPath();
        ctx.moveTo(mx - d, my - d); ctx.lineTo(mx + d, my + d); ctx.moveTo(mx + d, my - d); ctx.lineTo(mx - d, my + d); ctx.stroke();
      });
    }
  }
  function drawBursts(t) {
    bursts.forEach(function (b) {
      var age = t - b[0];
      if (age < 0 || age > BURST_S) return;
      var a = 1 - age / BURST_S, x = px(b[2][0]), y = py(b[2][1]);
      var c = b[1] === 'first' ? '#1f9d55' : (b[1] === 'dup' ? '#d64545' : '#e08a00');
      ctx.strokeStyle = alpha(c, a); ctx.lineWidth = 3; ctx.beginPath();
      ctx.arc(x, y, view.cell * (0.4 + 0.8 * (1 - a)), 0, 2 * Math.PI); ctx.stroke();
      if (b[1] === 'coll') {
        ctx.fillStyle = alpha(c, a); ctx.font = 'bold ' + Math.round(view.cell * 0.6) + 'px system-ui, sans-serif';
        ctx.textAlign = 'center'; ctx.fillText('!', x, y - view.cell * 0.55);
      }
    });
  }
  function drawRobots(states) {
    states.forEach(function (s, r) {
      var x = px(s.x), y = py(s.y), rad = view.cell * 0.36, ang = s.heading * Math.PI / 2;
      var dx = Math.sin(ang), dy = -Math.cos(ang);
      ctx.fillStyle = 'rgba(0,0,0,0.15)'; ctx.beginPath(); ctx.arc(x + 1.5, y + 2, rad, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = color(r); ctx.strokeStyle = '#fff'; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(x, y, rad, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      var tip = rad * 1.55, wing = rad * 0.62;
      ctx.fillStyle = color(r); ctx.beginPath();
      ctx.moveTo(x + dx * tip, y + dy * tip);
      ctx.lineTo(x + dx * rad * 0.6 - dy * wing, y + dy * rad * 0.6 + dx * wing);
      ctx.lineTo(x + dx * rad * 0.6 + dy * wing, y + dy * rad * 0.6 - dx * wing);
      ctx.closePath(); ctx.fill(); ctx.strokeStyle = '#fff'; ctx.lineWidth = 1.2; ctx.stroke();
      ctx.fillStyle = '#fff'; ctx.font = 'bold ' + Math.max(9, Math.round(rad * 0.95)) + 'px system-ui, sans-serif';
      ctx.textAlign = 'center'; ctx.textBaseline = 'middle'; ctx.fillText(String(r), x, y + 0.5);
      if (SPEEDS || RTAGS) {
        var lab = (SPEEDS ? '\u00d7' + Number(SPEEDS[r]).toFixed(2) : '') +
                  (RTAGS && RTAGS[r].length ? ' [' + RTAGS[r].join(',') + ']' : '');
        ctx.fillStyle = '#222'; ctx.font = Math.max(8, Math.round(rad * 0.7)) + 'px system-ui, sans-serif';
        ctx.textBaseline = 'top'; ctx.fillText(lab, x, y + rad + 2);
      }
      ctx.textBaseline = 'middle';
      ctx.textBaseline = 'alphabetic';
    });
  }

  // ---- side panel -------------------------------------------------------------------------
  var COUNTER_ROWS = [
    ['s_sum', 'steps (team, S\u03a3)'], ['s_max', 'steps (max robot)'], ['completions', 'targets completed'],
    ['duplicate_visits', 'duplicate visits'], ['-'], ['m_sum', 'publications'], ['m_state', '\u2003state reports'],
    ['m_intent', '\u2003collision intents'], ['m_alloc', '\u2003allocator messages'],
    ['copies_delivered', 'copies delivered'], ['copies_dropped', 'copies dropped'], ['-'],
    ['alloc_calls', 'allocator calls'], ['collision_preventions', 'collision preventions'],
    ['quarantines', 'quarantines'], ['stall_recoveries', 'stall recoveries']];
  function finalValue(name) { return name === 'completions' ? (REC.completed ? M : '') : REC[name]; }
  function buildPanel() {
    var tb = document.querySelector('#counters tbody'), html = '';
    COUNTER_ROWS.forEach(function (row) {
      if (row[0] === '-') { html += '<tr class="group"><td colspan="3"></td></tr>'; return; }
      var fin = finalValue(row[0]);
      html += '<tr><td>' + row[1] + '</td><td id="counter-' + row[0] + '" data-counter="' + row[0] +
        '">0</td><td class="final">' + (fin === undefined || fin === null ? '' : fin) + '</td></tr>';
    });
    tb.innerHTML = html;
    var rb = document.querySelector('#robots tbody'), rows = '';
    for (var r = 0; r < N; r++) {
      rows += '<tr><td><span class="swatch" style="background:' + color(r) + '"></span>r' + r + '</td>' +
        '<td id="robot-steps-' + r + '">0</td><td id="robot-firsts-' + r + '">0</td>' +
        '<td id="robot-calls-' + r + '">0</td><td id="robot-goal-' + r + '">-</td></tr>';
    }
    rb.innerHTML = rows;
  }
  var callCum = [];
  (function () {
    for (var r = 0; r < N; r++) callCum.push([]);
    EV.forEach(function (e) { if (e[1] === 'call') callCum[e[2]].push(e[0]); });
  })();
  function describe(e) {
    var t = e[0].toFixed(2).padStart(7) + ' r' + e[2] + ' ', kind = e[1];
    if (kind === 'move') {
      var s = t + 'moves to ' + cellText([e[3], e[4]]);
      if (e[6]) return ['first', s + '  \u2713 first completion'];
      if (e[7]) return ['dup', s + '  duplicate visit'];
      return ['', s];
    }
    if (kind === 'pose') return ['', t + 'turns to ' + 'NESW'[e[5]]];
    if (kind === 'call') return [e[3] ? '' : 'idle', t + 'allocator call \u2192 ' + (e[3] ? cellText(e[3]) : 'none') +
      (e[4].length > 1 ? '  route ' + e[4].map(cellText).join(' ') : '')];
    if (kind === 'clear') return ['', t + 'goal cleared'];
    if (kind === 'coll') return ['safety', t + 'collision prevented at ' + cellText([e[3], e[4]])];
    if (kind === 'quar') return ['safety', t + 'quarantines ' + cellText([e[3], e[4]]) + ' until ' + e[5].toFixed(1) + ' s'];
    if (kind === 'stall') return ['safety', t + 'stall recovery'];
    if (kind === 'pub') {
      var what = e[4] === 'state' ? 'state ' + cellText(e[5]) : (e[4] === 'intent' ? 'intent \u2192 ' + cellText(e[5][1]) :
        e[5].type + (e[5].cell ? ' ' + cellText(e[5].cell) : '') + (e[5].release ? ' release' : ''));
      return [e[7].length ? 'drop' : '', t + 'sends ' + what + (e[7].length ? '  dropped to r' + e[7].join(',r') : '')];
    }
    return null;
  }
  function updatePanel(t, c, states) {
    document.getElementById('clock').innerHTML = t.toFixed(2) + ' s<small>of ' + END.toFixed(2) + ' s</small>';
    COUNTER_ROWS.forEach(function (row) {
      if (row[0] === '-') return;
      document.getElementById('counter-' + row[0]).textContent = String(c[row[0]]);
    });
    for (var r = 0; r < N; r++) {
      document.getElementById('robot-steps-' + r).textContent = c.steps[r];
      document.getElementById('robot-firsts-' + r).textContent = c.firsts[r];
      document.getElementById('robot-calls-' + r).textContent = bisectRight(callCum[r], t);
      document.getElementById('robot-goal-' + r).textContent = cellText(states[r].goal);
    }
    var lines = [], showMsgs = layers.messages;
    for (var i = c.eventIndex - 1; i >= 0 && lines.length < 40; i--) {
      var e = EV[i];
      if (e[1] === 'recv' || e[1] === 'path' || (e[1] === 'pub' && (!showMsgs || (e[4] === 'intent' && !layers.intents)))) continue;
      var d = describe(e);
      if (d) lines.push('<span class="' + d[0] + '">' + d[1].replace(/</g, '&lt;') + '</span>');
    }
    document.getElementById('log').innerHTML = lines.join('');
  }

  // ---- timeline strip ------------------------------------------------------------------------
  var strip = document.getElementById('strip');
  function drawStrip() {
    var w = strip.clientWidth, h = strip.clientHeight, dpr = window.devicePixelRatio || 1;
    strip.width = Math.round(w * dpr); strip.height = Math.round(h * dpr);
    var sc = strip.getContext('2d'); sc.setTransform(dpr, 0, 0, dpr, 0, 0);
    sc.fillStyle = '#f0f2f6'; sc.fillRect(0, 0, w, h);
    var bins = Math.max(1, Math.floor(w / 3)), drops = new Array(bins).fill(0), peak = 0;
    pubs.forEach(function (p) { var b = Math.min(bins - 1, Math.floor(p[0] / Math.max(END, 1e-9) * bins)); drops[b] += p[7].length; });
    drops.forEach(function (d) { peak = Math.max(peak, d); });
    drops.forEach(function (d, b) {
      if (!d) return; var hh = (h - 4) * d / peak;
      sc.fillStyle = 'rgba(214,69,69,0.35)'; sc.fillRect(b * w / bins, h - hh, w / bins, hh);
    });
    var MC = { first: '#1f9d55', dup: '#d64545', coll: '#e08a00', quar: '#7b4dd1' };
    marks.forEach(function (m) {
      var x = m[0] / Math.max(END, 1e-9) * (w - 2) + 1; sc.fillStyle = MC[m[1]];
      sc.fillRect(x - 1, m[1] === 'first' || m[1] === 'dup' ? 0 : h / 2, 2, h / 2);
    });
  }

  // ---- playback ------------------------------------------------------------------------------
  var slider = document.getElementById('slider'), playBtn = document.getElementById('play');
  var speedSel = document.getElementById('speed');
  var state = { t: 0, playing: false, lastFrame: null };
  slider.max = String(SLIDER_MAX);
  function render() {
    var t = state.t, states = [];
    for (var r = 0; r < N; r++) states.push(robotAt(r, t));
    var c = countersAt(t);
    drawGrid(); drawQuarantines(t); drawTrails(states); drawPlans(states); drawTargets(t);
    drawMessages(t, states); drawBursts(t); drawRobots(states);
    updatePanel(t, c, states);
    document.getElementById('timeText').textContent = t.toFixed(2) + ' / ' + END.toFixed(2) + ' s';
    document.body.dataset.atEnd = t >= END ? 'true' : 'false';
  }
  function seek(t, fromSlider) {
    state.t = Math.min(Math.max(t, 0), SLIDER_MAX / 1000);
    if (!fromSlider) slider.value = String(Math.round(state.t * 1000));
    render();
  }
  function setPlaying(on) {
    state.playing = on; state.lastFrame = null;
    playBtn.textContent = on ? '\u275a\u275a Pause' : '\u25b6 Play';
    document.body.dataset.playing = on ? 'true' : 'false';
    if (on) { if (state.t >= SLIDER_MAX / 1000) seek(0); requestAnimationFrame(tick); }
  }
  function tick(now) {
    if (!state.playing) return;
    if (state.lastFrame !== null) {
      var dt = Math.min((now - state.lastFrame) / 1000, 0.1) * parseFloat(speedSel.value);
      seek(state.t + dt);
      if (state.t >= SLIDER_MAX / 1000) { setPlaying(false); return; }
    }
    state.lastFrame = now;
    requestAnimationFrame(tick);
  }
  var NOTABLE = EV.map(function (e, i) { return e[1] === 'move' || e[1] === 'call' || e[1] === 'coll' || e[1] === 'quar' || e[1] === 'stall' ? e[0] : null; })
    .filter(function (t) { return t !== null; });
  function stepEvent(dir) {
    setPlaying(false);
    var i = dir > 0 ? bisectRight(NOTABLE, state.t + 1e-9) : bisectLeft(NOTABLE, state.t - 1e-9) - 1;
    if (i >= 0 && i < NOTABLE.length) seek(NOTABLE[i]); else seek(dir > 0 ? SLIDER_MAX / 1000 : 0);
  }
  playBtn.addEventListener('click', function () { setPlaying(!state.playing); });
  document.getElementById('prev').addEventListener('click', function () { stepEvent(-1); });
  document.getElementById('next').addEventListener('click', function () { stepEvent(1); });
  slider.addEventListener('input', function () { seek(parseInt(slider.value, 10) / 1000, true); });
  Object.keys(layers).forEach(function (name) {
    var box = document.getElementById('layer-' + name);
    box.checked = layers[name];
    box.addEventListener('change', function () { layers[name] = box.checked; render(); });
  });
  document.addEventListener('keydown', function (ev) {
    if (ev.target === slider) return;
    if (ev.key === ' ') { ev.preventDefault(); setPlaying(!state.playing); }
    else if (ev.key === 'ArrowRight') stepEvent(1);
    else if (ev.key === 'ArrowLeft') stepEvent(-1);
    else if (ev.key === 'End') seek(SLIDER_MAX / 1000);
    else if (ev.key === 'Home') seek(0);
  });
  window.addEventListener('resize', function () { resize(); drawStrip(); render(); });

  // ---- header: identity and the trace-versus-record check -------------------------------------
  var AGREE = ['s_sum', 's_max', 'duplicate_visits', 'm_sum', 'm_state', 'm_intent', 'm_alloc',
               'copies_delivered', 'copies_dropped', 'alloc_calls', 'collision_preventions',
               'quarantines', 'stall_recoveries'];
  function checkRecord() {
    var badge = document.getElementById('agreement');
    if (!H.record) { badge.textContent = 'no record'; badge.className = 'badge bad'; return; }
    var c = countersAt(Infinity), bad = AGREE.filter(function (k) { return c[k] !== REC[k]; });
    if ((c.completions === M) !== Boolean(REC.completed)) bad.push('completed');
    if (Math.abs(c.completion_gini - REC.completion_gini) > 1e-9) bad.push('completion_gini');
    badge.textContent = bad.length ? 'trace \u2260 record: ' + bad.join(', ') : '\u2713 trace agrees with record';
    badge.className = 'badge ' + (bad.length ? 'bad' : 'ok');
    document.body.dataset.agrees = bad.length ? 'false' : 'true';
  }
  var ident = [REC.algorithm, REC.objective, REC.channel || REC.comm_model,
               'scenario ' + REC.scenario_id, 'seed ' + REC.seed].filter(function (x) { return x !== undefined; });
  document.getElementById('title').textContent = 'Trial replay \u2014 ' + (REC.algorithm || 'trial');
  document.getElementById('meta').textContent = ident.join(' \u00b7 ') + ' \u00b7 ' + G + '\u00d7' + G +
    ' grid, ' + N + ' robots, ' + M + ' targets \u00b7 ' + (REC.termination || '') +
    (REC.mission_time_s !== undefined && REC.mission_time_s !== null ? ' in ' + Number(REC.mission_time_s).toFixed(2) + ' s' : '') +
    (RELEASE ? ' \u00b7 releases ' + RELEASE.filter(function (x) { return x > 0; }).length + ' during the mission' : '') +
    (SPEEDS ? ' \u00b7 speeds ' + SPEEDS.map(function (v) { return Number(v).toFixed(2); }).join('/') : '');
  buildPanel(); checkRecord(); resize(); drawStrip(); seek(0);
  window.mrtabenchReplay = { seek: seek, countersAt: countersAt, end: END, state: state };
})();
