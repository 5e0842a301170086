// shadelab.widget: the viewer (viewer.js, whose text comes first in this module) in a notebook, on
// anywidget. Requests go to the kernel as custom messages; a frame comes back as one message, its stats
// with the encoded image as a binary buffer. The view, method and size are the model's traits, so Python can
// set them (the kernel then sends that frame) and read what the user did (sent as a "saved" message once its
// frame arrived; the kernel sets the traits without syncing them back).
const SAVED = ["method", "split", "view", "azimuth", "elevation", "distance"];
const MIME = {png: "image/png", jpeg: "image/jpeg", webp: "image/webp"};

export default {
  render({model, el}) {
    const root = document.createElement("div");
    el.appendChild(root);
    let alive = true;
    const viewer = mountViewer(root, {
      send: (request) => {
        if (!alive) return false;
        model.send({type: "request", request});
        return true;
      },
      colorbarSrc: (view) => model.get("_colorbars")[view] || "",  // made just after the first frame
      saved: (req) => {  // the user's view, once drawn, into the kernel's traits (Python reads it back)
        const view = {};
        for (const k of SAVED) view[k] = k === "split" ? (req.split || "") : req[k];
        if (alive) model.send({type: "saved", id: req.id, view});
      },
    });
    const onMessage = (msg, buffers) => {
      if (msg.type === "frame") viewer.frame(msg, new Blob([buffers[0]], {type: MIME[msg.format]}));
      else if (msg.type === "ops") viewer.ops(msg);
      else if (msg.type === "error") viewer.error(msg);
    };
    const onChange = () => {  // set from Python: the controls follow (the kernel sends the frame itself)
      const values = {};
      for (const k of [...SAVED, "width", "height"]) values[k] = model.get(k);
      viewer.set(values);
    };
    const onDisconnect = () => {  // the kernel died or restarted: the widget's comm is gone
      alive = false;
      viewer.status("disconnected from the kernel: run the cell again to reconnect");
      root.dataset.disconnected = "1";
    };
    model.on("msg:custom", onMessage);
    model.on("comm_live_update", onDisconnect);
    for (const k of [...SAVED, "width", "height"]) model.on("change:" + k, onChange);
    viewer.start(model.get("_methods"), {...model.get("_scene"), width: model.get("width"),
                                          height: model.get("height")});
    viewer.set({method: model.get("method"), split: model.get("split"), view: model.get("view"),
                azimuth: model.get("azimuth"), elevation: model.get("elevation"),
                distance: model.get("distance")}, true);
    viewer.status("waiting for the first frame…");
    return () => {
      model.off("msg:custom", onMessage);
      model.off("comm_live_update", onDisconnect);
      for (const k of [...SAVED, "width", "height"]) model.off("change:" + k, onChange);
    };
  },
};
