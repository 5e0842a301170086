// shadelab view: the page. Mounts the viewer (viewer.js) and carries its requests and frames over the
// server's WebSocket (/ws): a JSON stats message, then the frame's image as a binary message.
import {mountViewer} from "./viewer.js";

const viewer = mountViewer(document.getElementById("app"), {
  send: (msg) => {
    if (!ws || ws.readyState !== WebSocket.OPEN) return false;
    ws.send(JSON.stringify(msg));
    return true;
  },
  colorbarSrc: (view) => "/api/colorbar/" + view + ".png",
});
let ws = null;
let pending = null;  // the stats message whose image is the next binary message

function connect() {
  ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  ws.binaryType = "blob";
  ws.onopen = () => { viewer.status("waiting for the first frame…"); viewer.ask(false); };
  ws.onclose = () => {
    viewer.status("disconnected from the server; retrying…");
    setTimeout(connect, 2000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data !== "string") {
      const meta = pending;
      pending = null;
      if (meta) viewer.frame(meta, ev.data);
      return;
    }
    const msg = JSON.parse(ev.data);
    if (msg.type === "frame") pending = msg;
    else if (msg.type === "ops") viewer.ops(msg);
    else if (msg.type === "error") viewer.error(msg);
  };
}

async function start() {
  const [methods, scene] = await Promise.all([fetch("/api/methods").then((r) => r.json()),
    fetch("/api/scene").then((r) => r.json())]);
  viewer.start(methods, scene);
  connect();
}

start().catch((e) => viewer.error({error: "could not start the viewer: " + e}));
