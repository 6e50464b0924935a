"""The page around a Meshcat scene: text labels carried by the bodies, an HTML legend and a time
slider over the recorded move, injected into ``Meshcat.StaticHtml()`` (HTML/JavaScript that
uses the page's own three.js, ``MeshCat.THREE``, and ``viewer``). Used by the machine view
(:mod:`drillrivet.optimization.view_scene`) and the robot view
(:mod:`drillrivet.optimization.view_robot`).

Example
-------
>>> page = annotate_html("<html><body></body></html>", Decorations(duration_s=3.0), "a <title>")
>>> 'id="dr-slider"' in page and "a &lt;title&gt;" in page
True
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

__all__ = ["Decorations", "annotate_html", "LEGEND"]

#: legend: (CSS colour, what it is) — colours of the plant (optimization/plant.py) and of this module
LEGEND = (
    ("#33a02c", "bracket (workpiece table) on the POGO columns"),
    ("#ff8c1a", "upper effector: drilling tool, tip T"),
    ("#1f78b4", "lower effector: bucking bar O_t"),
    ("#6e6e6e", "gantry rails and portal (travel of X)"),
    ("#b0c4de", "panel, tangent at the rivet point P"),
    ("#d62728", "rivet point P and its normal (arrow)"),
)


@dataclass
class Decorations:
    """Where :func:`decorate` put things: labels as (Meshcat path of the carrying body,
    position in that body's frame in m, text, CSS colour)."""

    labels: list[tuple[str, list[float], str, str]] = field(default_factory=list)
    tool_point_m: list[float] | None = None   # the tool point at the zero pose, base frame (m)
    duration_s: float = 0.0
    scale_m: float = 1.0                  # the machine's reach: sizes labels and markers
    legend: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


_JS = r"""
<style>
#dr-legend{position:fixed;left:10px;bottom:10px;background:rgba(255,255,255,.92);border:1px solid #999;
  padding:8px 10px;font:13px system-ui,sans-serif;z-index:10;max-width:360px}
#dr-legend b{display:block;margin-bottom:4px}
#dr-legend span.sw{display:inline-block;width:14px;height:14px;margin-right:6px;vertical-align:-2px;border:1px solid #555}
#dr-time{position:fixed;left:10px;top:10px;background:rgba(255,255,255,.92);
  border:1px solid #999;padding:6px 10px;font:13px system-ui,sans-serif;z-index:10}
#dr-time input{width:320px;vertical-align:middle}
</style>
<div id="dr-legend"><b>__TITLE__</b>__ITEMS__</div>
<div id="dr-time"><button id="dr-play">play</button> time <input id="dr-slider" type="range" min="0"
  max="__DURATION__" step="0.01" value="__DURATION__"> <span id="dr-t">__DURATION__ s</span>
  <span style="color:#555">(zero pose at 0 s, adjusted pose at __DURATION__ s)</span></div>
<script>
(function(){
  const LABELS = __LABELS__;
  function sprite(text, colour){
    const THREE = MeshCat.THREE;
    const c = document.createElement("canvas"), g = c.getContext("2d"), px = 44;
    g.font = "bold " + px + "px sans-serif";
    const w = Math.ceil(g.measureText(text).width) + 16;
    c.width = w; c.height = px + 16;
    g.font = "bold " + px + "px sans-serif";
    g.fillStyle = "rgba(255,255,255,1.0)"; g.fillRect(0, 0, w, px + 16);
    g.fillStyle = colour; g.textBaseline = "middle"; g.fillText(text, 8, (px + 16) / 2);
    const tex = new THREE.CanvasTexture(c);
    if (THREE.SRGBColorSpace !== undefined) { tex.colorSpace = THREE.SRGBColorSpace; }
    const mat = new THREE.SpriteMaterial({map: tex, depthTest: false, transparent: true, toneMapped: false});
    const s = new THREE.Sprite(mat);
    const h = __LABEL_HEIGHT__;
    s.scale.set(h * w / (px + 16), h, 1);
    s.center.set(0, 0.5);
    s.renderOrder = 999;
    s.userData.aspect = w / (px + 16);
    return s;
  }
  const SPRITES = [];
  function addLabels(){
    LABELS.forEach(function(l, i){
      const path = l[0].split("/").filter(function(x){return x.length;}).concat(["label_" + i]);
      const node = viewer.scene_tree.find(path);
      const s = sprite(l[2], l[3]);
      node.set_object(s);
      s.position.set(l[1][0], l[1][1], l[1][2]);
      s.userData.anchor = s.position.clone();
      SPRITES.push(s);
    });
    viewer.set_dirty();
    window.drillrivetLabels = LABELS.length;
  }
  // Labels whose anchors are close on the screen would overlap: in the current view, stack
  // each label above the ones it would cover (a shift along the camera's up direction).
  function declutter(){
    const THREE = MeshCat.THREE, cam = viewer.camera, el = viewer.renderer.domElement;
    const W = el.clientWidth, H = el.clientHeight, h = __LABEL_HEIGHT__;
    SPRITES.forEach(function(s){ s.position.copy(s.userData.anchor); });
    viewer.scene.updateMatrixWorld(true);
    const up = new THREE.Vector3(0, 1, 0).applyQuaternion(cam.getWorldQuaternion(new THREE.Quaternion()));
    const items = SPRITES.map(function(s){
      const p = s.getWorldPosition(new THREE.Vector3()), q = p.clone().project(cam);
      const d = p.distanceTo(cam.getWorldPosition(new THREE.Vector3()));
      const ph = h / (2 * d * Math.tan(cam.fov * Math.PI / 360)) * H;
      return {s: s, p: p, x: (q.x + 1) / 2 * W, y: (1 - q.y) / 2 * H, ph: ph, pw: ph * s.userData.aspect};
    }).sort(function(a, b){ return b.y - a.y; });
    const placed = [];
    let moved = 0;
    items.forEach(function(it){
      let top = it.y - it.ph / 2;
      for (let again = true, n = 0; again && n < 50; n++) {
        again = false;
        placed.forEach(function(b){
          if (it.x < b.x + b.w && b.x < it.x + it.pw && top < b.top + b.h && b.top < top + it.ph) {
            top = b.top - it.ph - 1; again = true;
          }
        });
      }
      const dy = (it.y - it.ph / 2) - top;
      if (dy > 0) {
        const target = it.p.clone().addScaledVector(up, dy / it.ph * h);
        it.s.position.copy(it.s.parent.worldToLocal(target));
        moved += 1;
      }
      placed.push({x: it.x, w: it.pw, top: top, h: it.ph});
    });
    viewer.set_dirty();
    window.drillrivetMovedLabels = moved;
  }
  const slider = document.getElementById("dr-slider"), out = document.getElementById("dr-t");
  slider.addEventListener("input", function(){
    viewer.animator.pause(); viewer.animator.seek(parseFloat(slider.value));
    out.textContent = parseFloat(slider.value).toFixed(2) + " s";
  });
  document.getElementById("dr-play").addEventListener("click", function(){
    viewer.animator.seek(0); viewer.animator.play();
  });
  setTimeout(function(){
    addLabels();
    try { viewer.animator.seek(__DURATION__); } catch (e) {}
    setTimeout(function(){ try { declutter(); } catch (e) { console.error(e); } }, 300);
  }, 1500);
})();
</script>
"""


def annotate_html(html: str, dec: Decorations, title: str, label_height: float = 0.11) -> str:
    """The static Meshcat page with the labels, the legend and the time slider; labels are
    ``label_height`` times the machine's reach high."""
    from html import escape

    label_height_m = label_height * dec.scale_m
    # every text comes from a description (machine, joint, point names): escaped as HTML in
    # the page, and as JSON that cannot close the <script> element in the labels
    items = "".join(f'<div><span class="sw" style="background:{escape(c)}"></span>{escape(t)}</div>'
                    for c, t in (dec.legend or LEGEND))
    items += ('<div style="margin-top:4px;color:#5b2c83">purple labels: joints (axis and motion); '
              'black/colour labels: frames</div>')
    labels = (json.dumps(dec.labels).replace("<", "\\u003c").replace(">", "\\u003e")
              .replace("&", "\\u0026"))
    js = (_JS.replace("__TITLE__", escape(title)).replace("__ITEMS__", items)
          .replace("__DURATION__", f"{dec.duration_s:g}").replace("__LABELS__", labels)
          .replace("__LABEL_HEIGHT__", f"{label_height_m:g}"))
    i = html.rfind("</body>")
    return html[:i] + js + html[i:] if i >= 0 else html + js
