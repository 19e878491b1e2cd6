// The viewer's build worker (crates/viewer/src/web_worker.rs): a second instance of the same
// module, which builds the model the page posts ({name, bytes, depth}) and posts its progress
// and the result back, so that the page goes on drawing frames while it builds.
import init, { build_in_worker } from "./svdag.js";

const ready = init();
self.onmessage = async (event) => {
  await ready;
  const { name, bytes, depth } = event.data;
  build_in_worker(name, bytes, depth);
};
