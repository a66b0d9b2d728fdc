// A served study's pages: consent, instructions, the trials (page.js), the end. Text only.
"use strict";

const DEFAULT_CONSENT = "This study records how you steer a robot arm on the screen: your " +
  "moves, their times and whether you reach the target. Nothing else is recorded.";
const DEFAULT_INSTRUCTIONS = "Each trial shows a task: move the arm from S to T. The computer " +
  "refuses every move that would collide. The instruction above the panes says how to steer.";

function show(stage) {
  for (const name of ["consent", "instructions", "trials", "done"]) {
    document.getElementById(name + "-section").classList.toggle("hidden", name !== stage);
  }
}

function startTrials() {
  show("trials");
  if (!document.getElementById("trial-script")) {
    const script = document.createElement("script");
    script.id = "trial-script"; script.src = "page.js";
    document.body.appendChild(script);
  }
}

function finish(code, problem) {
  show("done");
  if (problem) document.getElementById("done-text").textContent =
    "The study stopped: " + problem + ". Please tell the experimenter.";
  document.getElementById("code").textContent = code ? "Completion code: " + code : "";
}

window.cspaceStudy = (message) => {
  if (message.type === "done") { state.done = true; finish(message.completion_code, message.problem); }
};

async function post(path) {
  const response = await fetch(path, {method: "POST", credentials: "same-origin"});
  if (!response.ok) throw new Error(await response.text());
  return response.json();
}

async function load() {
  const response = await fetch("state", {credentials: "same-origin"});
  if (!response.ok) {
    document.getElementById("connection").textContent = await response.text(); return;
  }
  const state = await response.json();
  document.getElementById("consent-text").textContent = state.consent || DEFAULT_CONSENT;
  document.getElementById("instructions-text").textContent =
    state.instructions || DEFAULT_INSTRUCTIONS;
  if (state.stage === "consent") show("consent");
  else if (state.stage === "instructions") show("instructions");
  else if (state.stage === "trials") startTrials();
  else finish(state.completion_code, state.problem);
}

document.getElementById("agree").addEventListener("click", async () => {
  await post("agree"); show("instructions");
});
document.getElementById("begin").addEventListener("click", async () => {
  await post("begin"); startTrials();
});
load();
