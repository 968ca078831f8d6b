version: "1"
dds: {topic_prefix: a"b}
