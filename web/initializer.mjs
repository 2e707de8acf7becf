// trunk's loading hooks: the download progress of the .wasm on the page's loading box.
export default function initializer() {
  const bar = () => document.getElementById("progress");
  const status = (text) => {
    const s = document.getElementById("status");
    if (s.dataset.state !== "error") s.textContent = text; // keep a graphics error visible
  };
  return {
    onStart: () => status("downloading endonav…"),
    onProgress: ({ current, total }) => {
      const share = total ? Math.min(1, current / total) : 0;
      bar().value = share;
      status(`downloading endonav: ${(current / 1e6).toFixed(1)} of ${(total / 1e6).toFixed(1)} MB`);
    },
    onComplete: () => status("compiling…"),
    onSuccess: () => {},
    onFailure: (error) => {
      status(`endonav could not load: ${error}`);
      document.getElementById("status").dataset.state = "error";
    },
  };
}
