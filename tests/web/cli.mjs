// Command-line parsing shared by the Node test programs (foxglove_client.mjs,
// dashboard_screenshot.mjs): `--name VALUE` or `--name=VALUE`, flags without a value, --help.
// A bad argument prints the reason and the usage, and exits 1.
export function makeCli(tool, usage) {
  const usageError = (msg) => {
    console.error(`${tool}: ${msg}\n${usage}`);
    process.exit(1);
  };
  const checked = (ok, what) => (v, name) => {
    const n = Number(v);
    if (!ok(n)) usageError(`${name} must be ${what}, got ${v}`);
    return n;
  };
  return {
    usageError,
    positiveInt: checked((n) => Number.isSafeInteger(n) && n > 0, "a positive integer"),
    nonNegativeInt: checked((n) => Number.isSafeInteger(n) && n >= 0, "a non-negative integer"),
    positiveNumber: checked((n) => Number.isFinite(n) && n > 0, "a positive number"),
    /// `valued`: option -> setter of its value; `flags`: option -> setter without a value.
    parse(argv, valued, flags = {}) {
      for (let i = 0; i < argv.length; i++) {
        let a = argv[i];
        let inline = null;
        const eq = a.indexOf("=");
        if (a.startsWith("--") && eq > 0) {
          inline = a.slice(eq + 1);
          a = a.slice(0, eq);
        }
        if (a === "--help" || a === "-h") {
          console.log(usage);
          process.exit(0);
        } else if (flags[a]) {
          flags[a]();
        } else if (valued[a]) {
          const v = inline !== null ? inline : argv[++i];
          if (v === undefined) usageError(`${a} needs a value`);
          valued[a](v);
        } else {
          usageError(`unknown argument ${argv[i]}`);
        }
      }
    },
  };
}
