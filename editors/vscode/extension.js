// The ctool extension: starts `ctoolc lsp` for .ctool files (docs/editors.md).
// Highlighting comes from syntaxes/ctool.tmLanguage.json, everything else
// (diagnostics, hover, navigation, completion, formatting, the deadlock
// quick fix) from the language server.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("ctool");
  const command = config.get("server.path") || "ctoolc";
  const serverOptions = { command, args: ["lsp"] };
  const clientOptions = {
    documentSelector: [
      { scheme: "file", language: "ctool" },
      { scheme: "untitled", language: "ctool" },
    ],
    initializationOptions: { deadlockIdleMs: config.get("deadlockIdleMs", 1500) },
  };
  client = new LanguageClient("ctool", "ctool language server", serverOptions, clientOptions);
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
