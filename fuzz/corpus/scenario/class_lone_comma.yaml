# expect: exit 2 key (document)
,
