[1, 2, {version: 1}]
