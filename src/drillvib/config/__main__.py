"""``python -m drillvib.config``: regenerate the preset files ``presets/<name>.toml``."""

from drillvib.config.toml import write_builtin_presets

if __name__ == "__main__":
    for path in write_builtin_presets():
        print(path)
