// Starts the explorer. A file, not an inline script, so that the server's Content-Security-Policy
// can allow scripts from this origin only (`script-src 'self'`).
import init from "/frontend.js";
init({ module_or_path: "/frontend_bg.wasm" }).catch((e) => {
  document.body.textContent = "The explorer could not start: " + e;
});
