// motionhub's pages: a "copy" button on each block of code. Local, no dependency.
document.addEventListener("DOMContentLoaded", () => {
  for (const block of document.querySelectorAll("pre.copy")) {
    const button = document.createElement("button");
    button.textContent = "copy";
    button.addEventListener("click", async () => {
      await navigator.clipboard.writeText(block.querySelector("code").textContent);
      button.textContent = "copied";
    });
    block.appendChild(button);
  }
});
