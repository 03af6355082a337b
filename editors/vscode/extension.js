// The VS Code client of the ddlc language server: starts `ddlc lsp` over stdio for .ddl files.
// Settings: ddlc.server.command (the ddlc executable), ddlc.server.debounceMs.
// Command "ddlc: Conclusions for facts…" sends the server's ddlc/reason request for the open lawset.
"use strict";
const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("ddlc");
  const command = config.get("server.command", "ddlc");
  const serverOptions = { command, args: ["lsp"], transport: TransportKind.stdio };
  const clientOptions = {
    documentSelector: [{ scheme: "file", language: "ddl" }],
    initializationOptions: { debounceMs: config.get("server.debounceMs", 100) },
  };
  client = new LanguageClient("ddlc", "ddlc language server", serverOptions, clientOptions);
  client.start();

  const output = vscode.window.createOutputChannel("ddlc conclusions");
  context.subscriptions.push(output);
  context.subscriptions.push(
    vscode.commands.registerCommand("ddlc.reason", async () => {
      const editor = vscode.window.activeTextEditor;
      if (!editor || editor.document.languageId !== "ddl") {
        vscode.window.showWarningMessage("ddlc: open a .ddl lawset first");
        return;
      }
      const text = await vscode.window.showInputBox({
        prompt: "Facts, separated by spaces or commas outside parentheses (e.g. cube sign(red))",
      });
      if (text === undefined) return;
      const facts = text.match(/[~¬-]?[A-Za-z_][A-Za-z0-9_]*(\([^)]*\))?/g) || [];
      try {
        const result = await client.sendRequest("ddlc/reason", { uri: editor.document.uri.toString(), facts });
        output.clear();
        output.appendLine(`facts: ${facts.join(", ") || "(none)"}`);
        for (const c of result.conclusions) {
          output.appendLine(`${c.tag} ${c.literal}${c.rule ? `   (${c.rule})` : ""}`);
        }
        for (const v of result.violations) {
          output.appendLine(`violated: ${v.literal} (${v.rule || "-"}, ${v.status})`);
        }
        output.show(true);
      } catch (e) {
        vscode.window.showErrorMessage(`ddlc: ${e.message || e}`);
      }
    })
  );
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
