/* mjinspect site: load the 3D viewer (model-viewer.min.js, 1 MB) only when a <model-viewer> on
   the page comes near the screen, so a first visit does not fetch it. A viewer inside a closed
   <details> is not laid out, so it is loaded when the block is opened and scrolled to. */
(function () {
  "use strict";
  var here = document.currentScript && document.currentScript.src;
  function load() {
    if (document.querySelector("script[data-mji-viewer]")) return;
    var s = document.createElement("script");
    s.type = "module";
    s.src = new URL("model-viewer.min.js", here || location.href).href;
    s.setAttribute("data-mji-viewer", "");
    document.head.appendChild(s);
  }
  function watch() {
    var viewers = document.querySelectorAll("model-viewer");
    if (!viewers.length) return;
    if (!("IntersectionObserver" in window)) return load();
    var seen = new IntersectionObserver(function (entries) {
      if (entries.some(function (e) { return e.isIntersecting; })) {
        seen.disconnect();
        load();
      }
    }, { rootMargin: "300px 0px" });
    viewers.forEach(function (v) { seen.observe(v); });
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", watch);
  else watch();
})();
