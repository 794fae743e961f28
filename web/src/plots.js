// The plots beside the 3D view (uPlot): vertical GRF, joint angles, BCM height, each with the
// playback time as its cursor; a click on a plot moves the playback there. Dashed: the take-off;
// dotted (a countermovement jump): the dip's lowest BCM.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

const PLOT_HEIGHT = 135;
const PLOTS = [
  { id: "plot-grf", title: "Vertical ground reaction force", unit: "body weights",
    series: [["vertical_grf_bw", "both feet", "#222"]] },
  { id: "plot-angles", title: "Joint angles, right leg (gait2392 signs)", unit: "deg",
    series: [["hip_flexion_r_deg", "hip flexion", "#2f6fde"], ["knee_angle_r_deg", "knee angle", "#d9480f"],
             ["ankle_angle_r_deg", "ankle angle", "#2b8a3e"]] },
  { id: "plot-bcm", title: "Body centre of mass height", unit: "m",
    cmjTitle: "Body centre of mass height (dotted: the dip's lowest)",
    series: [["bcm_height_m", "BCM height", "#a67c00"]] },
];
const TAKEOFF = { colour: "#888", dash: [5, 4] };
const LOWEST = { colour: "#a67c00", dash: [2, 3] };

// Vertical lines at the times of getMarkers(): [{t, colour, dash}].
function markers(getMarkers) {
  return {
    hooks: {
      drawAxes: (u) => {
        const { top, height } = u.bbox, ctx = u.ctx;
        for (const { t, colour, dash } of getMarkers()) {
          if (t == null) continue;
          const x = u.valToPos(t, "x", true);
          ctx.save();
          ctx.strokeStyle = colour;
          ctx.setLineDash(dash);
          ctx.beginPath();
          ctx.moveTo(x, top);
          ctx.lineTo(x, top + height);
          ctx.stroke();
          ctx.restore();
        }
      },
    },
  };
}

export class Plots {
  constructor(onSeek) {
    this.onSeek = onSeek;
    this.plots = [];
    this.marks = [];
  }

  #width(el) {
    return Math.max(240, el.clientWidth || el.parentElement.clientWidth);
  }

  show(series) {
    this.marks = [{ t: series.takeoff_s, ...TAKEOFF }, { t: series.lowest_bcm_s ?? null, ...LOWEST }];
    const cmj = series.motion === "cmj", time = series.plots.time_s;
    for (const p of this.plots) p.destroy();
    this.plots = PLOTS.map((spec) => {
      const el = document.getElementById(spec.id);
      el.replaceChildren();
      const opts = {
        title: cmj && spec.cmjTitle ? spec.cmjTitle : spec.title, width: this.#width(el), height: PLOT_HEIGHT,
        cursor: { y: false, drag: { x: false, y: false }, points: { size: 6 } },
        scales: { x: { time: false } },
        axes: [{ label: "time [s]", size: 36 }, { label: spec.unit, size: 52, space: 16 }],
        series: [{ label: "t [s]", value: (u, v) => (v == null ? "–" : v.toFixed(3)) },
                 ...spec.series.map(([, label, stroke]) => ({ label, stroke, width: 1.5,
                   value: (u, v) => (v == null ? "–" : v.toFixed(2)) }))],
        plugins: [markers(() => this.marks)],
      };
      const u = new uPlot(opts, [time, ...spec.series.map(([key]) => series.plots[key])], el);
      u.over.addEventListener("click", (e) => this.onSeek(u.posToVal(e.offsetX, "x")));
      return u;
    });
  }

  // The cursor of every plot at playback time t.
  setTime(t) {
    for (const u of this.plots) {
      const left = u.valToPos(t, "x");
      if (Number.isFinite(left)) u.setCursor({ left, top: u.over.clientHeight / 2 });
    }
  }

  resize() {
    for (const u of this.plots) u.setSize({ width: this.#width(u.root.parentElement), height: PLOT_HEIGHT });
  }
}
