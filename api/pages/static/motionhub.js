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

// The "try it" forms: the request (a picked file, or the JSON in the box) to the method's own route, then its answer
// to /try/record<route>, which draws it into a recording; the viewer opens on it.
async function tryIt(form) {
  const out = form.querySelector(".result");
  out.textContent = "working...";
  const file = form.querySelector("input[type=file]").files[0];
  let body, type = "application/json";
  if (file && form.dataset.text === "1") {
    body = await file.text();
    type = "text/plain";
  } else {
    let request;
    try {
      request = JSON.parse(form.querySelector("textarea").value);
    } catch (error) {
      out.textContent = `the request is not JSON: ${error.message}`;
      return;
    }
    if (file) {
      for (const key of form.dataset.replaces.split(",").filter(Boolean)) delete request[key];
      request.file_name = file.name;
      request.file_text = await file.text();
    }
    body = JSON.stringify(request);
  }
  const reply = await fetch(form.dataset.path, { method: "POST", headers: { "content-type": type }, body });
  const answer = await reply.json();
  if (!reply.ok) {
    out.textContent = `POST ${form.dataset.path} answered ${reply.status}: ${JSON.stringify(answer.detail)}`;
    return;
  }
  const recorded = await fetch(`/try/record${form.dataset.path}`, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify(answer),
  });
  const made = await recorded.json();
  if (!recorded.ok) {
    out.textContent = `the recording failed (${recorded.status}): ${JSON.stringify(made.detail)}`;
    return;
  }
  out.textContent = `POST ${form.dataset.path}: 200; opening the recording`;
  window.location.assign(made.viewer);
}

document.addEventListener("DOMContentLoaded", () => {
  for (const form of document.querySelectorAll("form.try")) {
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      tryIt(form);
    });
  }
});
